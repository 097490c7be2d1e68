// libFuzzer target: the hardened glTF/GLB wrapper (render/src/gltf/gltf_*.cpp over
// tinygltf, and asset_root.cpp for file references) on arbitrary asset bytes.
//
// Input: the asset itself, a .glb (by its magic) or .gltf text, loaded with load_gltf. File
// references resolve beneath the fuzzers' asset root (fuzz_support.hpp lists its files,
// among them symlinks out of the root, a directory and a FIFO), with base_dir "" for even
// input lengths and "models" for odd ones. Limits are the library's, smaller where they
// only cost time.
//
// A hostile asset must give a typed Error, never `internal`; an accepted one a scene whose
// meshes are sound: three coordinates per vertex, finite; normals absent or one per vertex;
// colours (RGBA in [0, 1]) and texture coordinates (finite) absent or one per vertex;
// indices in whole primitives of the mesh's topology and inside the vertices; triangles
// (points and segments counting one each) and objects within the limits; finite
// transforms; materials named by objects present, and textures by materials, each with an
// image of width * height RGBA bytes. Loading through a
// GltfCache must agree with load_gltf, and a second load hits the cache.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include <shadepipe/gltf.hpp>

#include "fuzz_support.hpp"

namespace {

using shadepipe::fuzz::check;
using namespace shadepipe;

GltfOptions fuzz_options(std::size_t size) {
  GltfOptions o;
  o.asset_root = fuzz::asset_root();
  o.base_dir = size % 2 == 0 ? "" : "models";
  o.limits.max_bytes = std::size_t{1} << 20;
  o.limits.max_json_bytes = std::size_t{1} << 20;
  o.limits.max_triangles = 100'000;
  o.limits.max_objects = 256;
  o.limits.max_vertices = 300'000;
  return o;
}

void check_scene(const GltfScene& s, const GltfLimits& limits) {
  check(s.objects.size() <= limits.max_objects, "objects within the limit");
  std::uint64_t triangles = 0;
  for (const GltfObject& o : s.objects) {
    const InlineMesh& m = o.mesh_data;
    check(m.positions.size() % 3 == 0, "three coordinates per vertex");
    for (const double p : m.positions) check(std::isfinite(p), "finite positions");
    check(m.normals.empty() || m.normals.size() == m.positions.size(), "a normal per vertex");
    const std::size_t vertices = m.positions.size() / 3;
    check(m.colors.empty() || m.colors.size() == 4 * vertices, "a colour per vertex");
    for (const double c : m.colors) check(c >= 0.0 && c <= 1.0, "colours in [0, 1]");
    check(m.texcoords.empty() || m.texcoords.size() == 2 * vertices, "a (u, v) per vertex");
    for (const double t : m.texcoords) check(std::isfinite(t), "finite texture coordinates");
    for (const std::uint32_t i : m.indices) check(i < vertices, "indices inside the vertices");
    const std::size_t n = m.indices.empty() ? vertices : m.indices.size();
    switch (m.topology) {
      case Topology::triangles:
        check(n % 3 == 0, "whole triangles");
        triangles += n / 3;
        break;
      case Topology::lines:
        check(n % 2 == 0 && n > 0, "whole segments");
        triangles += n / 2;
        break;
      case Topology::line_loop:
      case Topology::line_strip:
        check(n >= 2, "a line has two vertices");
        triangles += m.topology == Topology::line_loop ? n : n - 1;
        break;
      case Topology::points:
        check(n >= 1, "a point");
        triangles += n;
        break;
    }
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) check(std::isfinite(o.model[c][r]), "finite node transforms");
    check(o.material.empty() || s.materials.contains(o.material), "materials exist");
  }
  check(triangles <= limits.max_triangles, "triangles within the limit");
  for (const auto& [name, material] : s.materials)
    check(material.diffuse_texture.empty() || s.textures.contains(material.diffuse_texture),
          "textures exist");
  for (const auto& [name, texture] : s.textures) {
    check(texture.image != nullptr, "a texture has an image");
    const Image& im = *texture.image;
    check(im.width > 0 && im.height > 0 &&
              im.rgba.size() == std::size_t(im.width) * std::size_t(im.height) * 4,
          "an image of width * height RGBA bytes");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const GltfOptions options = fuzz_options(size);
  auto scene = load_gltf(bytes, options);
  if (!scene) {
    check(scene.error().code != ErrorCode::internal, "a hostile asset is not an internal error");
    check(!scene.error().message.empty(), "an error says what is wrong");
    return 0;
  }
  check_scene(scene.value(), options.limits);

  GltfCache cache(2, std::size_t{1} << 30);  // room for any scene of these limits
  auto first = cache.load(bytes, options);
  check(first.ok(), "the cache accepts what load_gltf accepts");
  check((*first)->objects.size() == scene->objects.size(), "the cache gives the same scene");
  auto second = cache.load(bytes, options);
  check(second.ok() && second.value() == first.value(), "a second load is the cached scene");
  check(cache.hits() == 1, "the second load hit the cache");
  return 0;
}
