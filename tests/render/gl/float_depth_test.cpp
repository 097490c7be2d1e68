// The float colour target of EXR output and the depth readback: unclamped values above 1
// (a light brighter than 1) survive where the 8-bit image is unchanged, the EXR holds the
// float buffer exactly, and the depth of an exact sphere matches the analytic ray-sphere
// distance to a relative 1e-4 inside, +infinity on the background.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <shadepipe/image_codec.hpp>
#include <shadepipe/renderer.hpp>

#include "gl_fixture.hpp"

namespace shadepipe {
namespace {

/// The default scene's unit sphere, exact, seen from (0, 0, 5) at 64 x 48 without MSAA,
/// lit by a light four times as bright as 1.
Scene bright_sphere() {
  Scene scene = default_scene();
  scene.width = 64;
  scene.height = 48;
  scene.msaa = 1;
  scene.camera.eye = {0.0, 0.0, 5.0};
  std::get<SphereMesh>(scene.objects[0].mesh).exact = true;
  scene.lights[0].diffuse = glm::dvec3(4.0);
  return scene;
}

double largest(const FloatImage& f) {
  double m = 0.0;
  for (const double v : f.rgba) m = std::max(m, v);
  return m;
}

TEST(FloatOutput, UnclampedKeepsValuesAboveOneAndTheSameEightBitImage) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  RenderOptions clamped;
  clamped.float_output = true;
  auto a = renderer.render(bright_sphere(), clamped);
  ASSERT_TRUE(a) << a.error().message;
  RenderOptions unclamped = clamped;
  unclamped.unclamped = true;
  auto b = renderer.render(bright_sphere(), unclamped);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_LE(largest(a->float_image), 1.0);
  EXPECT_GT(largest(b->float_image), 2.0);
  EXPECT_EQ(a->image.rgba, b->image.rgba) << "the clamp is the only difference";

  auto codec = ImageCodec::load(ImageFormat::exr);
  if (!codec) GTEST_SKIP() << "no OpenImageIO module: " << codec.error().message;
  auto exr = codec.value()->encode(b->float_image, ImageFormat::exr, true);
  ASSERT_TRUE(exr) << exr.error().message;
  auto back = codec.value()->decode(exr.value());
  ASSERT_TRUE(back) << back.error().message;
  for (std::size_t i = 0; i < back->rgba.size(); ++i)
    ASSERT_EQ(double(back->rgba[i]), b->float_image.rgba[i]) << "value " << i;
}

TEST(DepthOutput, MatchesTheAnalyticSphereInside) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  const Scene scene = bright_sphere();
  RenderOptions options;
  options.depth = true;
  auto out = renderer.render(scene, options);
  ASSERT_TRUE(out) << out.error().message;
  ASSERT_EQ(out->depth.size(), std::size_t(scene.width) * scene.height);

  const double t = std::tan(scene.camera.fov_y_deg * M_PI / 360.0);
  const double aspect = double(scene.width) / scene.height;
  int inside = 0, background = 0;
  double worst = 0.0;
  for (int y = 0; y < scene.height; ++y) {
    for (int x = 0; x < scene.width; ++x) {
      // The eye ray through the pixel centre, z = -1, against the sphere at (0, 0, -5).
      const double dx = (2.0 * (x + 0.5) / scene.width - 1.0) * t * aspect;
      const double dy = (1.0 - 2.0 * (y + 0.5) / scene.height) * t;
      const double a = dx * dx + dy * dy + 1.0;  // |d|^2; o - c = (0, 0, 5), d.(o - c) = -5
      const double disc = 25.0 - a * 24.0;       // (d.(o-c))^2 - |d|^2 (|o-c|^2 - r^2)
      const float got = out->depth[std::size_t(y) * scene.width + x];
      if (disc < 0.0) {
        // Well outside the silhouette: nothing drawn.
        if (disc < -0.05) {
          EXPECT_EQ(got, std::numeric_limits<float>::infinity()) << x << "," << y;
          ++background;
        }
        continue;
      }
      const double hit = (5.0 - std::sqrt(disc)) / a;  // the distance along -z: z = -hit
      if (disc < 0.2) continue;                        // the silhouette's pixels
      worst = std::max(worst, std::abs(got - hit) / hit);
      ++inside;
    }
  }
  EXPECT_GT(inside, 200);
  EXPECT_GT(background, 1000);
  EXPECT_LE(worst, 1e-4) << "largest relative depth error inside the sphere";
}

}  // namespace
}  // namespace shadepipe
