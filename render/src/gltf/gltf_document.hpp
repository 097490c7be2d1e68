// The guarded front of tinygltf: bytes of a .gltf or .glb in, a tinygltf::Model out, or an
// Error naming the glTF path at fault.
//
// tinygltf 2.7.0 trusts its input (see api/REQUEST.md#safety-and-limits), so it only ever sees
// a document that has passed shadepipe's own checks: the GLB container is split and
// re-assembled by this code, the JSON is depth-checked as text and then checked field by
// field for everything tinygltf stores in an int or size_t or indexes with (so its casts
// are exact and no index it follows is out of range), buffer URIs obey the asset rules,
// and the sections tinygltf is not trusted with (images, textures, samplers) or that a scene
// never draws (animations, skins) are removed before tinygltf parses the rest. The checks
// read textures, samplers, images and the materials' texture references themselves
// (Document's texture tables), for the loader to decode the images it needs
// (gltf_textures.cpp), and note what the asset has that shadepipe leaves out. Files are
// opened only by the FsCallbacks here, beneath the asset root.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/gltf.hpp>

#include "gltf/asset_root.hpp"
#include "gltf/tinygltf.hpp"

// Hidden like tinygltf's own types, which Document holds.
#pragma GCC visibility push(hidden)
namespace shadepipe::gltf_detail {

/// Something the asset has that is not drawn: said in GltfScene::warnings as
/// "glTF POINTER: TEXT".
struct Note {
  std::string pointer;  ///< the glTF JSON pointer of what is left out
  std::string text;
};

/// A material's baseColorTexture (a glTF textureInfo), as checked.
struct TextureRef {
  int texture = -1;             ///< index into Document::textures
  std::uint64_t tex_coord = 0;  ///< the TEXCOORD_n set (KHR_texture_transform's override applied)
  std::string pointer;          ///< ".../pbrMetallicRoughness/baseColorTexture"
  /// KHR_texture_transform as the 3x3 matrix T * R * S of (u, v, 1); identity without it.
  glm::dmat3 transform{1.0};
};

/// What a material asks of textures.
struct MaterialTextures {
  std::optional<TextureRef> base_color;
  /// The other texture slots it fills (normalTexture, occlusionTexture, emissiveTexture,
  /// metallicRoughnessTexture), by pointer: none is drawn.
  std::vector<std::string> others;
};

/// glTF's enumerations of a sampler; 0 where the asset leaves a filter undefined.
struct SamplerEntry {
  int mag_filter = 0, min_filter = 0;
  int wrap_s = 10497, wrap_t = 10497;  // REPEAT
};

struct TextureEntry {
  std::string name;
  int sampler = -1;  ///< -1: glTF's default sampler (repeat, filters undefined)
  int source = -1;   ///< image index; -1 when only an extension gives one (basisu, webp)
};

/// An image: exactly one of a URI (data: or a file reference, as written) or a bufferView.
struct ImageEntry {
  std::string uri;
  int buffer_view = -1;
  std::string mime_type;
};

struct Document {
  tinygltf::Model model;
  std::vector<FileStamp> files;  ///< external files read (for cache revalidation)
  std::vector<MaterialTextures> material_textures;  ///< one per material
  std::vector<TextureEntry> textures;
  std::vector<SamplerEntry> samplers;
  std::vector<ImageEntry> images;
  std::vector<Note> notes;  ///< what the document checks found left out
};

/// Checks, sanitises and parses the asset. `root` may be null (no asset root: file
/// references are refused with asset_denied).
Result<Document> parse_document(std::span<const std::uint8_t> bytes, const GltfOptions& options,
                                const AssetRoot* root);

/// Percent-decoding exactly as tinygltf's dlib::urldecode does before it joins a URI to its
/// base directory ('+' becomes a space; "%2e%2e" becomes ".."). Image URIs are decoded the
/// same way, so that one rule holds for every reference.
std::string url_decode(std::string_view s);

/// The JSON nesting depth of `text` (arrays and objects; strings and escapes respected),
/// scanning no further than the first position deeper than `limit`.
int json_depth(std::string_view text, int limit);

}  // namespace shadepipe::gltf_detail
#pragma GCC visibility pop
