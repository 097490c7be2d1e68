// GL tier: hidden back faces of closed primitives are left out (HiddenFaces::automatic) and
// the image is the one the whole mesh gives, byte for byte: over seeded random views of
// spheres, tori and cubes (perspective and orthographic, mirrored and stretched, every
// shading, MSAA 1 to 4, overlapping objects, views changing and coming back), and frames
// that may not be culled draw every triangle.
#include <gtest/gtest.h>

#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <cmath>
#include <cstdint>
#include <string>

#include "gl_fixture.hpp"

namespace shadepipe {
namespace {

/// splitmix64: the same sequence with every standard library.
struct Random {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }
  int pick(std::initializer_list<int> values) { return values.begin()[next() % values.size()]; }
};

RendererOptions options(HiddenFaces cull) {
  RendererOptions o = testing::test_renderer_options();
  o.cull_hidden = cull;
  return o;
}

MeshSource random_mesh(Random& r) {
  switch (r.next() % 4) {
    case 0:
      return CubeMesh{r.uniform(0.3, 2.0)};
    case 1:
      return TorusMesh{r.uniform(0.5, 1.2), r.uniform(0.05, 0.5), r.pick({3, 8, 48, 128}),
                       r.pick({3, 8, 24, 64})};
    default:
      return SphereMesh{r.uniform(0.3, 1.5), r.pick({3, 4, 7, 16, 64, 200, 512}),
                        r.pick({2, 3, 8, 32, 100, 256}), false};
  }
}

Scene random_scene(Random& r) {
  Scene s = default_scene();
  s.width = r.pick({64, 200, 256, 333});
  s.height = r.pick({64, 150, 256});
  s.msaa = r.pick({1, 1, 2, 4});
  s.shading = r.pick({0, 0, 1, 2}) == 0 ? Shading::phong
              : r.next() % 2            ? Shading::gouraud
                                        : Shading::flat;
  const double d = r.uniform(1.2, 8.0), theta = r.uniform(0.0, 6.283), phi = r.uniform(-1.4, 1.4);
  s.camera.eye = {d * std::cos(phi) * std::sin(theta), d * std::sin(phi),
                  d * std::cos(phi) * std::cos(theta)};
  s.camera.target = {r.uniform(-0.5, 0.5), r.uniform(-0.5, 0.5), r.uniform(-0.5, 0.5)};
  s.camera.near = r.pick({0, 1, 2}) == 0 ? 0.01 : r.next() % 2 ? 0.1 : 0.5;
  s.camera.far = r.pick({10, 100, 1000});
  if (r.next() % 5 == 0) {
    s.camera.projection = Projection::orthographic;
    s.camera.ortho_height = r.uniform(1.0, 5.0);
  } else {
    s.camera.fov_y_deg = r.uniform(15.0, 90.0);
  }
  Light parallel;
  parallel.position = {-1.0, -2.0, 1.0, 0.0};
  parallel.diffuse = {0.3, 0.5, 0.2};
  s.lights.push_back(parallel);
  s.materials["default"].shininess = r.pick({1, 16, 128});
  Object o;
  o.name = "o";
  o.mesh = random_mesh(r);
  glm::dvec3 scale;
  for (int k = 0; k < 3; ++k) scale[k] = r.uniform(0.3, 2.0) * (r.next() % 7 == 0 ? -1.0 : 1.0);
  o.model = compose_transform({r.uniform(-0.5, 0.5), r.uniform(-0.5, 0.5), r.uniform(-0.5, 0.5)},
                              {r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0), r.uniform(0.1, 1.0)},
                              r.uniform(0.0, 360.0), scale);
  s.objects = {o};
  if (r.next() % 3 == 0) {  // a second object, maybe intersecting the first
    Object p;
    p.name = "p";
    p.mesh = SphereMesh{0.4, 32, 16, false};
    p.model = compose_transform({r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0)},
                                {0.0, 1.0, 0.0}, 0.0, {1.0, 1.0, 1.0});
    s.objects.push_back(p);
  }
  return s;
}

struct Both {
  RenderOutput culled, whole;
};

Both render_both(Renderer& culling, Renderer& whole, const Scene& scene,
                 const RenderOptions& render = {}) {
  auto a = culling.render(scene, render);
  auto b = whole.render(scene, render);
  EXPECT_TRUE(a) << a.error().message;
  EXPECT_TRUE(b) << b.error().message;
  if (!a || !b) return {};
  EXPECT_EQ(b.value().stats.hidden_triangles, 0u);
  EXPECT_EQ(a.value().stats.triangles, b.value().stats.triangles);
  return {std::move(a).value(), std::move(b).value()};
}

TEST(HiddenFaces, RandomViewsDrawTheSameBytes) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer culling(*ctx, options(HiddenFaces::automatic));
  Renderer whole(*ctx, options(HiddenFaces::never));
  Random r{20261215};
  int culled_frames = 0;
  constexpr int kScenes = 60;
  for (int i = 0; i < kScenes; ++i) {
    const Scene scene = random_scene(r);
    Both both = render_both(culling, whole, scene);
    EXPECT_TRUE(both.culled.image.rgba == both.whole.image.rgba) << "scene " << i;
    culled_frames += both.culled.stats.hidden_triangles > 0;
  }
  // Close views and cut near planes are refused; most of the rest is culled.
  EXPECT_GE(culled_frames, kScenes / 3);
}

TEST(HiddenFaces, TheCanonicalSphereHidesMostOfItsFarSide) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer culling(*ctx, options(HiddenFaces::automatic));
  Renderer whole(*ctx, options(HiddenFaces::never));
  Scene s = default_scene();  // S1's sphere, 64 x 32
  s.msaa = 4;
  Both both = render_both(culling, whole, s);
  EXPECT_TRUE(both.culled.image.rgba == both.whole.image.rgba);
  // Seen from 3 radii the visible cap is a third of the sphere.
  EXPECT_GT(both.culled.stats.hidden_triangles, both.culled.stats.triangles / 2);
  // Float output (the stability checks' path) is culled the same way.
  RenderOptions floats;
  floats.float_output = true;
  Both f = render_both(culling, whole, s, floats);
  EXPECT_TRUE(f.culled.float_image.rgba == f.whole.float_image.rgba);
}

TEST(HiddenFaces, ViewsThatChangeAndComeBackReuseNothingStale) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer culling(*ctx, options(HiddenFaces::automatic));
  Renderer whole(*ctx, options(HiddenFaces::never));
  Scene s = default_scene();
  // The same mesh twice in one frame, at two places: each draw has its own view.
  Object second = s.objects[0];
  second.name = "second";
  second.model = compose_transform({1.2, 0.3, -1.0}, {0.0, 1.0, 0.0}, 30.0, {1.0, 1.0, 1.0});
  s.objects.push_back(second);
  for (double deg : {0.0, 40.0, 0.0, 40.0, 90.0}) {
    s.objects[0].model = compose_transform({0.0, 0.0, 0.0}, {1.0, 1.0, 0.0}, deg, {1.0, 1.0, 1.0});
    Both both = render_both(culling, whole, s);
    EXPECT_TRUE(both.culled.image.rgba == both.whole.image.rgba) << deg << " degrees";
    EXPECT_GT(both.culled.stats.hidden_triangles, 0u);
  }
}

TEST(HiddenFaces, FramesThatMayNotBeCulledDrawEveryTriangle) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer culling(*ctx, options(HiddenFaces::automatic));
  auto hidden = [&](const Scene& scene) -> std::uint64_t {
    auto out = culling.render(scene);
    EXPECT_TRUE(out) << out.error().message;
    return out ? out.value().stats.hidden_triangles : 0;
  };
  const Scene base = default_scene();
  ASSERT_GT(hidden(base), 0u);
  Scene s = base;
  s.materials["default"].diffuse.a = 0.5;  // blended: both sides are seen through it
  EXPECT_EQ(hidden(s), 0u);
  s = base;
  s.polygon_mode = PolygonMode::line;  // a wireframe shows the far side's edges
  EXPECT_EQ(hidden(s), 0u);
  s = base;
  s.camera.near = 2.5;  // the near plane cuts the sphere open
  EXPECT_EQ(hidden(s), 0u);
  EXPECT_EQ(hidden(s), 0u);  // the refusal is kept for the view, not forgotten
  EXPECT_GT(hidden(base), 0u) << "and a view that allows culling gets it again";
  s = base;
  s.objects[0].mesh = PlaneMesh{2.0, 8};  // not closed
  EXPECT_EQ(hidden(s), 0u);
  s = base;
  s.objects[0].mesh = SphereMesh{1.0, 64, 32, true};  // exact: a ray-cast proxy box
  EXPECT_EQ(hidden(s), 0u);
  s = base;
  CustomShaders shaders;  // a student's shader may show back faces (gl_FrontFacing)
  shaders.vertex =
      "#version 330 core\nin vec3 aPosition;\nuniform mat4 uModelViewProjection;\n"
      "void main() { gl_Position = uModelViewProjection * vec4(aPosition, 1.0); }\n";
  shaders.fragment =
      "#version 330 core\nout vec4 c;\n"
      "void main() { c = gl_FrontFacing ? vec4(1.0) : vec4(1.0, 0.0, 0.0, 1.0); }\n";
  s.shaders = shaders;
  EXPECT_EQ(hidden(s), 0u);
}

}  // namespace
}  // namespace shadepipe
