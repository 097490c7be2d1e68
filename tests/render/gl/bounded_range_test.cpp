// GL tier: per-fragment lighting with plain lengths (SP_BOUNDED_RANGE, api/NUMERICS.md). The
// renderer takes them only where every length involved is bounded (detail::bounded_range and
// a normal matrix far from singular), and there they must draw what the scaled lengths draw,
// to within one 8-bit level.
#include <gtest/gtest.h>

#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include "gl_fixture.hpp"
#include "scene/frame.hpp"

namespace shadepipe {
namespace {

using testing::difference;

bool bounded(const Scene& scene) {
  auto frame = detail::prepare_frame(scene);
  EXPECT_TRUE(frame) << frame.error().message;
  return frame && detail::bounded_range(frame.value());
}

TEST(BoundedRange, NeedsTheNearPlaneTheViewVolumeAndThePositionalLightsBounded) {
  const Scene base = default_scene();  // near 0.1, far 100, a point light 3.5 from the eye
  EXPECT_TRUE(bounded(base));
  Scene s = base;
  s.camera.near = 1e-7;
  EXPECT_FALSE(bounded(s)) << "near below 1e-6";
  s = base;
  s.camera.far = 2e12;
  EXPECT_FALSE(bounded(s)) << "the far plane beyond 1e12";
  s = base;
  s.camera.projection = Projection::orthographic;
  s.camera.ortho_height = 4e12;
  EXPECT_FALSE(bounded(s)) << "an orthographic view volume 2e12 high";
  s.camera.ortho_height = 4.0;
  EXPECT_TRUE(bounded(s));
  s = base;
  s.lights[0].position = {0.0, 0.0, 2e12, 1.0};
  EXPECT_FALSE(bounded(s)) << "a point light 2e12 away";
  s.lights[0].position = {0.0, 0.0, 2e12, 0.0};
  EXPECT_TRUE(bounded(s)) << "a parallel light has a direction, no distance";
}

TEST(BoundedRange, PlainLengthsDrawWhatScaledLengthsDraw) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Scene plain = default_scene();
  plain.msaa = 4;  // extrapolated positions at the silhouette, clamped under plain lengths
  Light spot;
  spot.position = {0.0, 3.0, 3.0, 1.0};
  spot.diffuse = spot.specular = {0.5, 0.4, 0.3};
  spot.attenuation = {1.0, 0.1, 0.01};
  spot.spot = Spot{{0.0, -3.0, -3.0}, 25.0, 8.0};
  plain.lights.push_back(spot);
  Light near_light = plain.lights[0];
  near_light.position = {0.6, 0.2, 1.0, 1.0};  // 0.17 off the sphere's surface
  near_light.attenuation = {0.5, 0.5, 2.0};
  plain.lights.push_back(near_light);
  ASSERT_TRUE(bounded(plain));
  // A dark point light 1e13 away adds nothing to the image but takes the bound away.
  Scene scaled = plain;
  Light far = plain.lights[0];
  far.position = {0.0, 0.0, 1e13, 1.0};
  far.ambient = far.diffuse = far.specular = {0.0, 0.0, 0.0};
  scaled.lights.push_back(far);
  ASSERT_FALSE(bounded(scaled));
  for (InlineLighting inline_lighting : {InlineLighting::never, InlineLighting::always}) {
    RendererOptions options;
    options.inline_lighting = inline_lighting;
    Renderer renderer(*ctx, options);
    auto a = renderer.render(plain);
    auto b = renderer.render(scaled);
    ASSERT_TRUE(a && b);
    const auto d = difference(a->image, b->image, 1);
    EXPECT_EQ(d.over, 0u) << "largest difference " << d.max;
    EXPECT_LE(d.max, 1);
  }
}

}  // namespace
}  // namespace shadepipe
