// Shared helpers of the GL test tiers: creating a context for a backend (skipping cleanly
// when the backend is absent, unless SHADEPIPE_REQUIRE_GL=1 says it must be there, as CI
// does), and writing actual/diff images into the build tree when a comparison fails.
#pragma once

#include <gtest/gtest.h>

#include <shadepipe/context.hpp>
#include <shadepipe/image.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/renderer.hpp>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

namespace shadepipe::testing {

inline bool require_gl() {
  const char* v = std::getenv("SHADEPIPE_REQUIRE_GL");
  return v != nullptr && std::string(v) == "1";
}

/// Renderer options of a test tier: SHADEPIPE_TEST_INLINE_LIGHTING=always or never runs it
/// with that InlineLighting (CTest runs the stability tier once more with `always`);
/// unset, the default.
inline RendererOptions test_renderer_options() {
  RendererOptions o;
  if (const char* v = std::getenv("SHADEPIPE_TEST_INLINE_LIGHTING")) {
    const std::string s = v;
    if (s == "always") o.inline_lighting = InlineLighting::always;
    if (s == "never") o.inline_lighting = InlineLighting::never;
  }
  return o;
}

/// A context of the backend, or nullptr after GTEST_SKIP / ADD_FAILURE explaining why.
inline std::unique_ptr<Context> make_context(Backend backend) {
  if (backend == Backend::osmesa && !osmesa_compiled()) return nullptr;
  ContextOptions options;
  options.backend = backend;
  auto ctx = Context::create(options);
  if (!ctx) {
    if (require_gl()) ADD_FAILURE() << "SHADEPIPE_REQUIRE_GL=1 but " << ctx.error().message;
    return nullptr;
  }
  return std::move(ctx.value());
}

#define SHADEPIPE_CONTEXT_OR_SKIP(var, backend)                                        \
  auto var = ::shadepipe::testing::make_context(backend);                              \
  if (!var) {                                                                          \
    if (!::shadepipe::testing::require_gl())                                           \
      GTEST_SKIP() << "no " << ::shadepipe::to_string(backend)                         \
                   << " context on this machine (set SHADEPIPE_REQUIRE_GL=1 to fail)"; \
    return;                                                                            \
  }

inline void write_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

/// Writes actual and an amplified |a - b| diff image next to the test binary.
inline void write_failure_images(const std::string& name, const Image& actual,
                                 const Image& expected) {
  const std::string dir = std::string(SHADEPIPE_BINARY_DIR) + "/failures";
  std::system(("mkdir -p '" + dir + "'").c_str());
  if (auto png = encode_png(actual)) write_file(dir + "/" + name + ".actual.png", png.value());
  if (actual.width == expected.width && actual.height == expected.height) {
    Image diff{actual.width, actual.height, std::vector<std::uint8_t>(actual.rgba.size())};
    for (std::size_t i = 0; i < diff.rgba.size(); i += 4) {
      int d = 0;
      for (int c = 0; c < 4; ++c)
        d = std::max(d, std::abs(actual.rgba[i + c] - expected.rgba[i + c]));
      const auto v = static_cast<std::uint8_t>(std::min(255, d * 16));
      diff.rgba[i] = v;
      diff.rgba[i + 1] = v;
      diff.rgba[i + 2] = v;
      diff.rgba[i + 3] = 255;
    }
    if (auto png = encode_png(diff)) write_file(dir + "/" + name + ".diff.png", png.value());
  }
  ADD_FAILURE() << "wrote " << dir << "/" << name << ".actual.png and .diff.png";
}

/// Largest per-channel difference and the count of pixels whose largest channel difference
/// exceeds `threshold`.
struct Difference {
  int max = 0;
  std::size_t over = 0;
};
inline Difference difference(const Image& a, const Image& b, int threshold) {
  Difference d;
  for (std::size_t i = 0; i + 3 < a.rgba.size() && i + 3 < b.rgba.size(); i += 4) {
    int m = 0;
    for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(a.rgba[i + c] - b.rgba[i + c]));
    d.max = std::max(d.max, m);
    if (m > threshold) ++d.over;
  }
  return d;
}

}  // namespace shadepipe::testing
