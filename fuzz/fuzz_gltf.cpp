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
// indices in whole triangles and inside the vertices; triangles and objects within the
// limits; finite transforms; materials named by objects present. Loading through a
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
    if (m.indices.empty()) {
      check(vertices % 3 == 0, "an unindexed mesh is whole triangles");
      triangles += vertices / 3;
    } else {
      check(m.indices.size() % 3 == 0, "indices come in whole triangles");
      for (const std::uint32_t i : m.indices) check(i < vertices, "indices inside the vertices");
      triangles += m.indices.size() / 3;
    }
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) check(std::isfinite(o.model[c][r]), "finite node transforms");
    check(o.material.empty() || s.materials.contains(o.material), "materials exist");
  }
  check(triangles <= limits.max_triangles, "triangles within the limit");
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
