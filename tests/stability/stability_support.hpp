// Helpers of the stability tier: rendering one scene on GL (with the float target, so NaN and
// infinity are visible) and with the float64 reference, checking that every channel is a
// finite number in [0, 1], and comparing two 8-bit images with a per-pixel limit and an
// aggregate one.
//
// Why pixels on object boundaries are held only to the aggregate limit: where a pixel centre
// lies (within rounding) on the edge between two objects, or an object and the background,
// GL's fill rule and the reference's sample-centre coverage may give it to different sides.
// Which pixels those are is found from a render of the scene by the reference with every
// object in one flat colour of its own (boundary_mask).
#pragma once

#include <gtest/gtest.h>

#include <shadepipe/image.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/reference.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "gl_fixture.hpp"

namespace shadepipe::stability {

/// Thresholds of one comparison of 8-bit images. Every use states why its numbers are what
/// they are.
struct Tolerance {
  int max_level = 1;              ///< largest channel difference, away from object boundaries
  double percent_over_two = 0.0;  ///< share of all pixels more than 2 levels off, in percent
};

/// "Suite.Test/param" as a file name.
inline std::string current_test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string s = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_') c = '_';
  return s;
}

/// SHADEPIPE_STABILITY_REPORT=1 prints every comparison's measured numbers (to re-derive the
/// thresholds on a new driver).
inline bool report() {
  const char* v = std::getenv("SHADEPIPE_STABILITY_REPORT");
  return v != nullptr && std::string(v) == "1";
}

/// Every channel of the image is finite and within [0, 1].
inline void expect_finite_unit(const FloatImage& image, const std::string& what) {
  std::size_t bad = 0, first = 0;
  for (std::size_t i = 0; i < image.rgba.size(); ++i) {
    const double v = image.rgba[i];
    if (std::isfinite(v) && v >= 0.0 && v <= 1.0) continue;
    if (bad++ == 0) first = i;
  }
  EXPECT_EQ(bad, 0u) << what << ": " << bad
                     << " channels are NaN, infinite or outside [0, 1]; the first is channel "
                     << first % 4 << " of pixel (" << (first / 4) % std::size_t(image.width) << ", "
                     << (first / 4) / std::size_t(image.width)
                     << ") = " << (bad ? image.rgba[first] : 0.0);
}

/// The GL render with its float image, checked for NaN, infinity and range.
inline std::optional<RenderOutput> render_gl(Renderer& renderer, const Scene& scene) {
  auto out = renderer.render(scene, RenderOptions{.float_output = true});
  if (!out) {
    ADD_FAILURE() << "GL render failed: " << out.error().message << " (at '" << out.error().path
                  << "')";
    return std::nullopt;
  }
  expect_finite_unit(out->float_image, "GL float image");
  return std::move(out).value();
}

/// The float64 reference render, checked like the GL one.
inline std::optional<FloatImage> render_ref(const Scene& scene) {
  auto out = render_reference(scene);
  if (!out) {
    ADD_FAILURE() << "reference render failed: " << out.error().message << " (at '"
                  << out.error().path << "')";
    return std::nullopt;
  }
  expect_finite_unit(out.value(), "reference image");
  return std::move(out).value();
}

/// true for the pixels whose 3 x 3 neighbourhood, in the reference's coverage, holds more
/// than one object (or an object and the background).
inline std::vector<bool> boundary_mask(const Scene& scene) {
  Scene ids = scene;
  ids.lights.clear();
  ids.global_ambient = glm::dvec3(0.0);
  ids.background = glm::dvec4(0.0);
  ids.materials.clear();
  for (std::size_t i = 0; i < ids.objects.size(); ++i) {
    Material m;
    m.ambient = m.specular = glm::dvec3(0.0);
    m.diffuse = glm::dvec4(0.0, 0.0, 0.0, 1.0);
    const double k = static_cast<double>(i + 1);
    m.emission = glm::dvec3(std::fmod(k * 0.125, 1.0), std::floor(k / 8.0) * 0.125, 0.5);
    ids.materials["id" + std::to_string(i)] = m;
    ids.objects[i].material = "id" + std::to_string(i);
  }
  const int w = scene.width, h = scene.height;
  std::vector<bool> mask(std::size_t(w) * std::size_t(h), false);
  auto ref = render_reference(ids);
  if (!ref) {
    ADD_FAILURE() << "reference id render failed: " << ref.error().message;
    return mask;
  }
  const Image id = quantize(ref.value());
  const auto same = [&](int x0, int y0, int x1, int y1) {
    for (int c = 0; c < 4; ++c)
      if (id.pixel(x0, y0)[c] != id.pixel(x1, y1)[c]) return false;
    return true;
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
          if (!same(x, y, nx, ny)) mask[std::size_t(y) * std::size_t(w) + std::size_t(x)] = true;
        }
  return mask;
}

/// Writes actual, expected (as ".reference.png") and diff images into the build tree.
inline void write_images(const std::string& label, const Image& actual, const Image& expected) {
  const std::string name = current_test_name() + "." + label;
  testing::write_failure_images(name, actual, expected);
  if (auto png = encode_png(expected))
    testing::write_file(std::string(SHADEPIPE_BINARY_DIR) + "/failures/" + name + ".reference.png",
                        png.value());
}

/// Compares two 8-bit images: the largest channel difference over the pixels not in
/// `boundary` (empty: every pixel counts), and the share of all pixels more than 2 levels
/// off. Writes images on failure.
inline void expect_within(const Image& actual, const Image& expected,
                          const std::vector<bool>& boundary, Tolerance tol,
                          const std::string& label) {
  ASSERT_EQ(actual.width, expected.width);
  ASSERT_EQ(actual.height, expected.height);
  int worst = 0, wx = -1, wy = -1;
  std::size_t over = 0;
  for (int y = 0; y < actual.height; ++y) {
    for (int x = 0; x < actual.width; ++x) {
      int d = 0;
      for (int c = 0; c < 4; ++c)
        d = std::max(d, std::abs(actual.pixel(x, y)[c] - expected.pixel(x, y)[c]));
      if (d > 2 && report() && over < 40)
        std::printf("[stability]   (%d, %d): %d levels\n", x, y, d);
      if (d > 2) ++over;
      const std::size_t i = std::size_t(y) * std::size_t(actual.width) + std::size_t(x);
      if (!boundary.empty() && boundary[i]) continue;
      if (d > worst) {
        worst = d;
        wx = x;
        wy = y;
      }
    }
  }
  const double percent =
      100.0 * static_cast<double>(over) / (double(actual.width) * double(actual.height));
  if (report())
    std::printf("[stability] %s %s: max %d at (%d, %d), %.3f%% over 2 levels\n",
                current_test_name().c_str(), label.c_str(), worst, wx, wy, percent);
  ::testing::Test::RecordProperty(label + "_max", worst);
  ::testing::Test::RecordProperty(label + "_percent_over_two", std::to_string(percent));
  EXPECT_LE(worst, tol.max_level) << label << ": pixel (" << wx << ", " << wy << ") is " << worst
                                  << " levels off";
  EXPECT_LE(percent, tol.percent_over_two)
      << label << ": " << over << " pixels are more than 2 levels off";
  if (worst > tol.max_level || percent > tol.percent_over_two)
    write_images(label, actual, expected);
}

/// A GL render and the reference render of one scene, both checked for NaN, infinity and
/// range, and compared with `tol` (object boundaries masked out of the per-pixel limit).
struct Compared {
  std::optional<RenderOutput> gl;
  std::optional<FloatImage> ref;
  explicit operator bool() const { return gl && ref; }
};

inline Compared compare_with_reference(Renderer& renderer, const Scene& scene, Tolerance tol,
                                       const std::string& label = "gl_vs_reference") {
  Compared c{render_gl(renderer, scene), render_ref(scene)};
  if (c) expect_within(c.gl->image, quantize(*c.ref), boundary_mask(scene), tol, label);
  return c;
}

/// The 8-bit value the quantisation of docs/MODEL.md gives v.
inline int level(double v) {
  return quantize(v);
}

/// Checks one pixel of a float image against an expected linear colour: within 1e-5 (float
/// rounding of a handful of operations on values <= 1) and within one level at 8 bits.
inline void expect_pixel(const FloatImage& image, int x, int y, const glm::dvec4& expected,
                         const std::string& what) {
  const double* px = image.pixel(x, y);
  for (int c = 0; c < 4; ++c) {
    EXPECT_NEAR(px[c], expected[c], 1e-5)
        << what << ": pixel (" << x << ", " << y << ") channel " << c;
    EXPECT_LE(std::abs(level(px[c]) - level(expected[c])), 1)
        << what << ": pixel (" << x << ", " << y << ") channel " << c;
  }
}

}  // namespace shadepipe::stability
