// The exact-sphere mode: spheres ray-cast in the fragment shader land within a level of the
// float64 truth, where the default 64 x 32 tessellation misses silhouette pixels and is off
// by a few levels inside.
#include <gtest/gtest.h>

#include <cmath>

#include <shadepipe/reference.hpp>
#include <shadepipe/renderer.hpp>

#include "gl_fixture.hpp"

namespace shadepipe {
namespace {

Scene sphere_scene(bool exact) {
  Scene scene = default_scene();
  std::get<SphereMesh>(scene.objects[0].mesh).exact = exact;
  return scene;
}

TEST(ExactSphere, WithinOneLevelOfTheReferenceWhereTheMeshIsNot) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  auto truth = render_reference(sphere_scene(true), ReferenceOptions{1, 0});
  ASSERT_TRUE(truth) << truth.error().message;
  const Image expected = quantize(truth.value());

  auto exact = renderer.render(sphere_scene(true));
  ASSERT_TRUE(exact) << exact.error().message;
  const auto e = testing::difference(exact->image, expected, 1);
  // Both sample the pixel centre, so they agree on coverage except where float and double
  // round a grazing ray differently: allow a handful of silhouette pixels, nothing inside.
  EXPECT_LE(e.over, 8u) << "largest difference " << e.max;
  if (e.over > 8u) testing::write_failure_images("exact_sphere", exact->image, expected);

  auto mesh = renderer.render(sphere_scene(false));
  ASSERT_TRUE(mesh) << mesh.error().message;
  const auto m = testing::difference(mesh->image, expected, 1);
  EXPECT_GT(m.over, 20 * std::max<std::size_t>(e.over, 1)) << "the mesh should be clearly worse";
}

TEST(ExactSphere, WritesTrueDepthSoIntersectionsAreRound) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  Scene scene = sphere_scene(true);
  scene.width = scene.height = 128;
  Object second = scene.objects[0];
  second.name = "second";
  second.model = compose_transform({0.6, 0, 0}, {0, 1, 0}, 0, {1, 1, 1});
  Material blue;
  blue.diffuse = {0.2, 0.3, 0.9, 1};
  scene.materials["blue"] = blue;
  second.material = "blue";
  scene.objects.push_back(second);
  auto gl = renderer.render(scene);
  auto ref = render_reference(scene, ReferenceOptions{1, 0});
  ASSERT_TRUE(gl && ref);
  const auto d = testing::difference(gl->image, quantize(ref.value()), 1);
  EXPECT_LE(d.over, 8u) << "largest difference " << d.max;
}

TEST(ExactSphere, MsaaAntialiasesTheSilhouettePerSample) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  if (ctx->max_samples() < 4) GTEST_SKIP() << "context has fewer than 4 samples";
  Renderer renderer(*ctx);
  Scene scene = sphere_scene(true);
  scene.width = scene.height = 128;
  auto plain = renderer.render(scene);
  scene.msaa = 4;
  auto msaa = renderer.render(scene);
  ASSERT_TRUE(plain && msaa);
  // Per-sample ray casting gives partially covered edge pixels; without it every pixel would
  // be either sphere or background.
  std::size_t partial = 0;
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x) {
      const std::uint8_t* a = plain->image.pixel(x, y);
      const std::uint8_t* b = msaa->image.pixel(x, y);
      if (a[0] != b[0] && (a[0] == 0 || b[0] == 0 || std::abs(a[0] - b[0]) > 8)) ++partial;
    }
  EXPECT_GT(partial, 100u);
}

/// Mean absolute difference in 8-bit levels over the RGB channels.
double mean_levels(const Image& a, const Image& b) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < a.rgba.size() && i + 3 < b.rgba.size(); i += 4)
    for (int c = 0; c < 3; ++c, ++n) sum += std::abs(a.rgba[i + c] - b.rgba[i + c]);
  return n ? sum / double(n) : 0.0;
}

TEST(ExactSphere, MsaaSamplesAreRoundedOnceAfterTheResolve) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  if (ctx->max_samples() < 4) GTEST_SKIP() << "context has fewer than 4 samples";
  Renderer renderer(*ctx);
  Scene scene = sphere_scene(true);
  scene.width = scene.height = 256;
  scene.msaa = 4;
  ReferenceOptions truth_options;
  truth_options.supersample = 4;
  auto truth = render_reference(scene, truth_options);
  ASSERT_TRUE(truth) << truth.error().message;
  const Image expected = quantize(truth.value());
  auto eight_bit = renderer.render(scene);
  auto floats = renderer.render(scene, RenderOptions{.float_output = true});
  ASSERT_TRUE(eight_bit && floats);
  // Each sample is shaded apart; stored as 8 bits and averaged, then rounded again, the
  // image had 3x the mean error of a single rounding (0.051 against 0.015 levels at
  // 512x512, BENCHMARKS.md). Float samples round once: the 8-bit image is as close to the
  // truth as the float one quantised (0.033 levels at 256x256), and well under the old error.
  const double e8 = mean_levels(eight_bit->image, expected);
  const double ef = mean_levels(floats->image, expected);
  EXPECT_LE(e8, ef * 1.05 + 0.002) << "8-bit " << e8 << " levels, float " << ef;
  EXPECT_LT(e8, 0.05) << "8-bit " << e8 << " levels";  // 0.090 with 8-bit samples, 256x256
}

}  // namespace
}  // namespace shadepipe
