// What the fuzz targets share: a check that aborts (libFuzzer then saves the input as a
// crash artifact), and the asset root that file references of fuzzed glTF assets and
// requests resolve beneath.
//
// The asset root is a real directory, since AssetRoot reads through openat2 beneath a
// directory descriptor: it is created once per process under $TMPDIR (or /tmp), holds a few
// files worth naming (a buffer, a .gltf and a .glb beside their buffer, a PNG, an empty file,
// a symlink inside, a symlink and a directory symlink out of the root, a directory, a FIFO),
// and is removed at exit. fuzz/make_seeds.cpp writes seeds that name these files.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include <shadepipe/image.hpp>
#include <shadepipe/png.hpp>

#include "gltf_builder.hpp"

namespace shadepipe::fuzz {

/// Aborts with a message when `ok` is false: an invariant the code under test promises.
inline void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
    std::abort();
  }
}

/// The cube of tests/gltf_builder.hpp with normals, indices and one material.
inline testing::GltfBuilder cube_asset() {
  testing::GltfBuilder b;
  const auto c = testing::cube_arrays();
  const int pos = b.add_vec3(c.positions);
  const int nrm = b.add_vec3(c.normals);
  const int idx = b.add_u16_indices(c.indices);
  const int mat = b.add_material(
      {{"name", "Red"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.2, 0.1, 1.0}}}}});
  b.add_node({{"name", "Cube"}, {"mesh", b.add_mesh(pos, nrm, idx, mat)}});
  b.add_scene({0});
  return b;
}

namespace detail {

inline void write_file(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

inline std::filesystem::path& temp_top() {
  static std::filesystem::path top;
  return top;
}

inline void remove_temp_top() {
  std::error_code ec;
  if (!temp_top().empty()) std::filesystem::remove_all(temp_top(), ec);
}

}  // namespace detail

/// A 4 x 2 PNG of straight RGBA, alpha varying: the texture of the asset root.
inline std::vector<std::uint8_t> texture_png() {
  Image image{4, 2, std::vector<std::uint8_t>(4 * 2 * 4)};
  for (std::size_t i = 0; i < image.rgba.size(); ++i)
    image.rgba[i] = static_cast<std::uint8_t>(37 * i);
  auto png = encode_png(image);
  check(png.ok(), "encode the texture PNG");
  return png.value();
}

/// The asset root (created on the first call). Its layout, relative to the root:
///   cube.bin, cube.glb, models/cube.gltf, models/cube.bin, img/tex.png, empty.bin,
///   alias.bin -> cube.bin, out.bin -> ../outside/secret.bin, outdir -> ../outside, sub/, fifo
inline const std::string& asset_root() {
  static const std::string root = [] {
    namespace fs = std::filesystem;
    const char* tmp = std::getenv("TMPDIR");
    std::string tmpl = std::string(tmp && *tmp ? tmp : "/tmp") + "/shadepipe-fuzz-XXXXXX";
    check(::mkdtemp(tmpl.data()) != nullptr, "mkdtemp for the asset root");
    detail::temp_top() = tmpl;
    std::atexit(detail::remove_temp_top);
    const fs::path top = tmpl;
    const fs::path r = top / "root";
    const testing::GltfBuilder cube = cube_asset();
    detail::write_file(top / "outside" / "secret.bin", {1, 2, 3, 4});
    detail::write_file(r / "cube.bin", cube.bin);
    detail::write_file(r / "cube.glb", cube.glb());
    detail::write_file(r / "models" / "cube.bin", cube.bin);
    detail::write_file(r / "models" / "cube.gltf", testing::bytes_of(cube.gltf("cube.bin")));
    detail::write_file(r / "img" / "tex.png", texture_png());
    detail::write_file(r / "empty.bin", {});
    fs::create_symlink("cube.bin", r / "alias.bin");
    fs::create_symlink(top / "outside" / "secret.bin", r / "out.bin");
    fs::create_symlink("../outside", r / "outdir");
    fs::create_directories(r / "sub");
    check(::mkfifo((r / "fifo").c_str(), 0600) == 0, "mkfifo in the asset root");
    return r.string();
  }();
  return root;
}

}  // namespace shadepipe::fuzz
