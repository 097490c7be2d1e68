// GL tier: the program binary cache (RendererOptions::shader_cache_dir). A renderer that
// starts with the directory another one filled loads its programs instead of compiling
// them and draws the same PNG bytes; a cache file that is corrupt, truncated, empty or
// another program's is compiled again, rewritten, and still draws the same bytes; a
// directory that cannot be created or written costs a warning, never the render. Each
// "process" here is a fresh RenderService (its own context and renderer, empty in-memory
// caches), so every hit is a hit on disk.
//
// A context without program binary formats (Mesa offers none when its own disk cache is
// disabled) makes the cache a no-op: the tests that need it skip with a message.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gl_fixture.hpp"
#include "protocol/request.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// A fresh directory under the build tree, removed with its contents at the end.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::path(SHADEPIPE_BINARY_DIR) / "shader_cache_test" /
              (name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

Request parse(const json& j) {
  auto r = parse_request(j);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r.value()) : Request{};
}

/// A lit sphere, small enough to be quick, built-in Phong.
json builtin_scene() {
  return {{"width", 96},
          {"height", 96},
          {"objects", {{{"mesh", {{"primitive", "sphere"}, {"slices", 24}, {"stacks", 12}}}}}}};
}

/// The same sphere through a caller's shaders. `nonce` goes into a comment: Mesa's own disk
/// cache skips compiling sources it has seen (and then reports no compile warnings), so a
/// test that needs the driver to compile uses sources no earlier run has used.
json custom_scene(const std::string& nonce) {
  json j = builtin_scene();
  j["shaders"] = {{"vertex",
                   "#version 330 core\n"
                   "in vec4 aPosition;\n"
                   "uniform mat4 uModelViewProjection;\n"
                   "void main() { gl_Position = uModelViewProjection * aPosition; }\n"},
                  {"fragment",
                   "#version 330 core\n"
                   "#extension GL_SHADEPIPE_no_such_extension : warn\n"
                   "// " +
                       nonce +
                       "\n"
                       "uniform vec3 uColor;\n"
                       "out vec4 color;\n"
                       "void main() { color = vec4(uColor, 1.0); }\n"},
                  {"uniforms", {{"uColor", {0.2, 0.4, 0.6}}}}};
  return j;
}

struct Rendered {
  bool ok = false;
  std::vector<std::uint8_t> png;
  RenderStats stats;
  std::vector<std::string> warnings;
  std::string gl_vendor;
};

/// Renders the scene on a new service (a new "process") whose renderers use `cache_dir`
/// ("" for none).
Rendered render_fresh(const json& scene, const std::string& cache_dir) {
  ContextOptions context;
  context.backend = Backend::egl_surfaceless;
  RendererOptions renderer;
  renderer.shader_cache_dir = cache_dir;
  auto service = RenderService::create(context, true, renderer);
  if (!service) {
    if (shadepipe::testing::require_gl()) ADD_FAILURE() << service.error().message;
    return {};
  }
  auto result = service.value()->render(parse(scene));
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  if (!result) return {};
  return {true, result->png, result->stats, result->warnings,
          service.value()->context()->gl_vendor()};
}

std::vector<fs::path> binaries(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".bin") out.push_back(entry.path());
  return out;
}

std::vector<char> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::vector<char>& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

#define RENDERED_OR_SKIP(var, scene, dir)                                                \
  const Rendered var = render_fresh(scene, dir);                                         \
  if (!var.ok) {                                                                         \
    if (!shadepipe::testing::require_gl()) GTEST_SKIP() << "no egl-surfaceless context"; \
    return;                                                                              \
  }                                                                                      \
  if (var.stats.shader_cache_misses == 0 && var.stats.shader_cache_hits == 0)            \
    GTEST_SKIP() << "this context offers no program binary format "                      \
                    "(GL_NUM_PROGRAM_BINARY_FORMATS is 0; Mesa has none when its own "   \
                    "disk cache is disabled), so the shader cache is a no-op";

TEST(ShaderCache, SecondProcessLoadsTheBinaryAndDrawsTheSamePngBytes) {
  TempDir dir("builtin");
  RENDERED_OR_SKIP(first, builtin_scene(), dir.str());
  EXPECT_EQ(first.stats.shader_cache_hits, 0);
  EXPECT_EQ(first.stats.shader_cache_misses, 1);
  ASSERT_EQ(binaries(dir.path()).size(), 1u);

  const Rendered second = render_fresh(builtin_scene(), dir.str());
  ASSERT_TRUE(second.ok);
  EXPECT_EQ(second.stats.shader_cache_hits, 1);
  EXPECT_EQ(second.stats.shader_cache_misses, 0);
  EXPECT_EQ(second.stats.shader_misses, 1);  // new to this process's memory, all the same
  EXPECT_EQ(second.png, first.png);
  EXPECT_TRUE(second.warnings.empty());

  const Rendered uncached = render_fresh(builtin_scene(), "");
  ASSERT_TRUE(uncached.ok);
  EXPECT_EQ(uncached.stats.shader_cache_hits + uncached.stats.shader_cache_misses, 0);
  EXPECT_EQ(uncached.png, first.png);
}

TEST(ShaderCache, OtherSourcesGetTheirOwnFile) {
  TempDir dir("variants");
  RENDERED_OR_SKIP(phong, builtin_scene(), dir.str());
  json gouraud = builtin_scene();
  gouraud["shading"] = "gouraud";
  const Rendered g1 = render_fresh(gouraud, dir.str());
  EXPECT_EQ(g1.stats.shader_cache_misses, 1);
  EXPECT_EQ(binaries(dir.path()).size(), 2u);
  const Rendered g2 = render_fresh(gouraud, dir.str());
  EXPECT_EQ(g2.stats.shader_cache_hits, 1);
  EXPECT_EQ(g2.png, g1.png);
  EXPECT_NE(g1.png, phong.png);
}

TEST(ShaderCache, CustomProgramsAreCachedWithTheirCompileWarnings) {
  TempDir dir("custom");
  const std::string nonce =
      std::to_string(::getpid()) + "-" +
      std::to_string(std::chrono::steady_clock::now().time_since_epoch().count());
  RENDERED_OR_SKIP(first, custom_scene(nonce), dir.str());
  EXPECT_EQ(first.stats.shader_cache_misses, 1);
  const Rendered second = render_fresh(custom_scene(nonce), dir.str());
  ASSERT_TRUE(second.ok);
  EXPECT_EQ(second.stats.shader_cache_hits, 1);
  EXPECT_EQ(second.png, first.png);
  EXPECT_EQ(second.warnings, first.warnings);
  // Mesa warns about the unknown extension ("#extension ...: warn"); another driver may
  // not, but then the two lists still agree.
  if (first.gl_vendor.starts_with("Mesa")) {
    ASSERT_EQ(first.warnings.size(), 1u);
    EXPECT_NE(first.warnings[0].find("GL_SHADEPIPE_no_such_extension"), std::string::npos)
        << first.warnings[0];
  }
}

TEST(ShaderCache, DamagedFilesAreCompiledAgainAndReplaced) {
  TempDir dir("damaged");
  RENDERED_OR_SKIP(good, builtin_scene(), dir.str());
  const std::vector<fs::path> files = binaries(dir.path());
  ASSERT_EQ(files.size(), 1u);
  const fs::path file = files.front();
  const std::vector<char> original = read_bytes(file);
  ASSERT_GT(original.size(), 200u);

  // Another program's file under this program's name: a foreign binary.
  TempDir other("damaged-other");
  json gouraud = builtin_scene();
  gouraud["shading"] = "gouraud";
  ASSERT_TRUE(render_fresh(gouraud, other.str()).ok);
  const std::vector<char> foreign = read_bytes(binaries(other.path()).front());

  struct Damage {
    const char* name;
    std::vector<char> bytes;
  };
  std::vector<Damage> damages;
  std::vector<char> flipped = original;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x5a);
  damages.push_back({"one byte flipped in the binary", flipped});
  std::vector<char> header = original;
  header[20] = static_cast<char>(header[20] ^ 0x01);  // the binary's length
  damages.push_back({"a length in the header changed", header});
  damages.push_back(
      {"truncated to half", {original.begin(), original.begin() + original.size() / 2}});
  damages.push_back({"empty", {}});
  damages.push_back({"another program's file", foreign});
  std::vector<char> garbage(original.size(), '\x7f');
  damages.push_back({"garbage of the right size", garbage});

  for (const Damage& d : damages) {
    SCOPED_TRACE(d.name);
    write_bytes(file, d.bytes);
    const Rendered fallback = render_fresh(builtin_scene(), dir.str());
    ASSERT_TRUE(fallback.ok);
    EXPECT_EQ(fallback.stats.shader_cache_hits, 0);
    EXPECT_EQ(fallback.stats.shader_cache_misses, 1);
    EXPECT_EQ(fallback.png, good.png);
    EXPECT_TRUE(fallback.warnings.empty());
    EXPECT_EQ(read_bytes(file), original) << "the damaged file was not rewritten";
    const Rendered again = render_fresh(builtin_scene(), dir.str());
    EXPECT_EQ(again.stats.shader_cache_hits, 1);
    EXPECT_EQ(again.png, good.png);
  }
}

TEST(ShaderCache, AnUnwritableDirectoryCostsOneWarningNotTheRender) {
  TempDir dir("unwritable");
  // /proc exists and nobody, root included, may create files in it.
  RENDERED_OR_SKIP(cannot_store, builtin_scene(), "/proc");
  EXPECT_EQ(cannot_store.stats.shader_cache_misses, 1);
  EXPECT_EQ(cannot_store.png, render_fresh(builtin_scene(), "").png);
  ASSERT_EQ(cannot_store.warnings.size(), 1u);
  EXPECT_NE(cannot_store.warnings[0].find("cannot store program binaries in /proc"),
            std::string::npos)
      << cannot_store.warnings[0];

  // A directory below a regular file cannot be created at all.
  std::ofstream(dir.path() / "file") << "not a directory";
  const std::string below_file = (dir.path() / "file" / "cache").string();
  const Rendered cannot_create = render_fresh(builtin_scene(), below_file);
  ASSERT_TRUE(cannot_create.ok);
  EXPECT_EQ(cannot_create.stats.shader_cache_hits + cannot_create.stats.shader_cache_misses, 0);
  EXPECT_EQ(cannot_create.png, cannot_store.png);
  ASSERT_EQ(cannot_create.warnings.size(), 1u);
  EXPECT_NE(cannot_create.warnings[0].find("cannot create its directory"), std::string::npos)
      << cannot_create.warnings[0];
}

TEST(ShaderCache, TheDirectoryStaysWithinItsBound) {
  TempDir dir("bound");
  RENDERED_OR_SKIP(first, builtin_scene(), dir.str());
  const std::uintmax_t one = fs::file_size(binaries(dir.path()).front());
  // Room for about three programs: the bound keeps at most 3/4 of it after each store.
  ContextOptions context;
  context.backend = Backend::egl_surfaceless;
  RendererOptions renderer;
  renderer.shader_cache_dir = dir.str();
  renderer.shader_cache_max_bytes = one * 4;
  auto service = RenderService::create(context, true, renderer);
  ASSERT_TRUE(service.ok());
  int stored = 0;
  for (const char* shading : {"flat", "gouraud", "phong"})
    for (const char* reflection : {"phong", "blinn-phong"}) {
      json scene = builtin_scene();
      scene["shading"] = shading;
      scene["reflection"] = reflection;
      auto result = service.value()->render(parse(scene));
      ASSERT_TRUE(result.ok());
      stored += result->stats.shader_cache_misses;
      std::uintmax_t total = 0;
      for (const fs::path& p : binaries(dir.path())) total += fs::file_size(p);
      EXPECT_LE(total, renderer.shader_cache_max_bytes);
    }
  EXPECT_GE(stored, 5);
  EXPECT_LT(binaries(dir.path()).size(), static_cast<std::size_t>(stored));
}

}  // namespace
}  // namespace shadepipe::server
