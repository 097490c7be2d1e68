// glTF 2.0 assets (.gltf and .glb) as scene values: one InlineMesh per primitive instance
// (triangles, lines or points, with vertex colours and texture coordinates), placed by its
// node's world transform, plus the asset's materials with their base colour textures,
// KHR_lights_punctual lights and cameras mapped onto shadepipe's lecture model, ready to
// merge into a Scene. What the asset has that is not drawn is listed in
// GltfScene::warnings with its glTF pointer.
//
// Assets come from clients, so loading is defensive throughout: file references resolve
// only beneath an asset root, the JSON is depth-checked before it is parsed, only the images
// of base colour textures are read, and only PNGs are decoded, within
// GltfLimits::max_texture_bytes (told from the PNG header before decoding), and every
// accessor, bufferView and sparse range is checked against its buffer before a byte is
// read. A hostile asset gets a typed Error (invalid_gltf with the glTF path in Error::path,
// asset_denied, limit_exceeded), never a crash. api/REQUEST.md ("glTF") documents the
// mappings.
#pragma once

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe {

/// Bounds on what one asset may cost. Past one, loading fails with limit_exceeded.
struct GltfLimits {
  std::size_t max_bytes = std::size_t{256} << 20;      ///< the asset, and each external buffer
  std::size_t max_json_bytes = std::size_t{64} << 20;  ///< the JSON (a .gltf, a GLB's chunk)
  int max_json_depth = 64;                             ///< nested arrays/objects in the JSON
  /// Summed over all primitive instances; each point and each line segment counts as one.
  std::uint64_t max_triangles = 8'000'000;
  std::size_t max_objects = 4096;           ///< primitive instances
  std::uint64_t max_vertices = 24'000'000;  ///< per accessor (elements read)
  /// Decoded RGBA bytes of the asset's images (4 per pixel), summed; an image file or
  /// data: URI is also at most max_bytes.
  std::size_t max_texture_bytes = std::size_t{256} << 20;
};

struct GltfOptions {
  /// Directory every file reference resolves beneath; empty refuses all file references
  /// (data: URIs and a GLB's own BIN chunk still work).
  std::string asset_root;
  /// Directory of the asset relative to asset_root, against which its URIs resolve; ""
  /// is the root itself. load_gltf_file sets it from the file's path.
  std::string base_dir;
  /// Scene to load: -1 takes the asset's "scene", or scene 0 when it names none.
  int scene = -1;
  /// When not empty, the scene with this name (overrides `scene`).
  std::string scene_name;
  GltfLimits limits;
  /// Decode the images of base colour textures. False (for a process that only validates,
  /// such as the server's supervisor): the images are read and their PNG headers checked
  /// against the limits, but libpng never runs, and each Texture's image is null; a PNG
  /// that does not decode is then only found where the asset is loaded with decoding.
  bool decode_images = true;
};

/// One primitive of one node.
struct GltfObject {
  std::string name;  ///< "NODE/PRIMITIVE": the node's name (or index), the primitive's index
  int node = -1, mesh = -1, primitive = -1;
  /// The primitive in its own space: positions, normals, indices, its topology (strips and
  /// fans of triangles already expanded), COLOR_0 and TEXCOORD_0.
  InlineMesh mesh_data;
  glm::dmat4 model{1.0};  ///< the node's world transform (scene root = identity), in double
  std::string material;   ///< key into GltfScene::materials; empty when the file gives none
};

/// A KHR_lights_punctual light placed by its node.
struct GltfLight {
  std::string name;  ///< the node's name (or index)
  int node = -1, light = -1;
  Light light_data;  ///< in the asset's world space (space = world)
};

/// A camera placed by its node.
struct GltfCamera {
  std::string name;  ///< the node's name (or index)
  int node = -1, camera = -1;
  Camera camera_data;  ///< in the asset's world space
};

struct GltfScene {
  int scene = -1;  ///< the scene that was loaded, -1 when the asset has none
  std::vector<GltfObject> objects;
  /// By the material's name, or its index when the name is empty, not unique, has a '/' or
  /// is all digits. A base colour texture sets Material::diffuse_texture to a key of
  /// `textures` (and its KHR_texture_transform, diffuse_texture_transform).
  std::map<std::string, Material> materials;
  /// The base colour textures the materials use, by the texture's name or index (the rule of
  /// materials); their images are null when GltfOptions::decode_images is false. Keys are the
  /// asset's own: a request prefixes them with the object's name, as it does materials ("duck/0"),
  /// so they cannot clash with a request's textures.
  std::map<std::string, Texture> textures;
  std::vector<GltfLight> lights;
  std::vector<GltfCamera> cameras;
  /// Illuminance in lux that maps onto the lecture's unit light (api/REQUEST.md, "glTF
  /// lights"): the most that any one of the asset's lights delivers to its bounds. 0 when
  /// the asset has no light with an intensity above 0.
  double reference_lux = 0.0;
  /// What the asset has that is not drawn, each "glTF POINTER: TEXT" (pointers of the same
  /// text listed together, a few at most), e.g. "glTF /animations/0: animations are not
  /// played; the asset is drawn in its rest pose".
  std::vector<std::string> warnings;
};

/// Loads a .glb (by its magic) or a .gltf (JSON text) from memory. External URIs resolve
/// beneath options.asset_root / options.base_dir.
///
/// Fails with invalid_gltf (Error::path is the glTF JSON pointer at fault, e.g.
/// "/accessors/3/byteOffset"), asset_denied (a file reference with no asset root, or one
/// leading outside it), io_error (a referenced file is missing) or limit_exceeded.
Result<GltfScene> load_gltf(std::span<const std::uint8_t> bytes, const GltfOptions& options);

/// Reads the asset at `relative` beneath options.asset_root (same checks as every file
/// reference) and loads it with base_dir set to its directory.
Result<GltfScene> load_gltf_file(std::string_view relative, const GltfOptions& options);

/// A placed camera moved by `model`: eye and target as points, up as a direction; near,
/// far and ortho_height scale with the transform along the view and up directions.
Camera place_camera(const Camera& camera, const glm::dmat4& model);

/// A world-space light moved by `model`: positions as points, parallel-light and spot
/// directions as directions. Attenuation is left as is (distances are world units).
Light place_light(const Light& light, const glm::dmat4& model);

/// Parsed assets kept by content, so a model rendered for many requests is parsed once.
/// Keyed by the asset's bytes (compared in full on a hit, not just hashed) and the options;
/// entries built from external files are revalidated by those files' stamps. Least
/// recently used entries go first once `max_entries` or `max_bytes` (bytes kept) is
/// passed. Not thread-safe: give each worker its own.
class GltfCache {
 public:
  explicit GltfCache(std::size_t max_entries = 32, std::size_t max_bytes = std::size_t{512} << 20);
  ~GltfCache();
  GltfCache(const GltfCache&) = delete;
  GltfCache& operator=(const GltfCache&) = delete;
  GltfCache(GltfCache&&) noexcept;
  GltfCache& operator=(GltfCache&&) noexcept;

  /// load_gltf through the cache. Errors are not cached.
  Result<std::shared_ptr<const GltfScene>> load(std::span<const std::uint8_t> bytes,
                                                const GltfOptions& options);
  /// load_gltf_file through the cache (the file is read each time; parsing is skipped).
  Result<std::shared_ptr<const GltfScene>> load_file(std::string_view relative,
                                                     const GltfOptions& options);

  std::size_t size() const;
  std::uint64_t hits() const;
  std::uint64_t misses() const;
  void clear();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace shadepipe
