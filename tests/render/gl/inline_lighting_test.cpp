// GL tier: lighting compiled into the built-in shaders as constants (InlineLighting). The
// constant path must draw exactly what the uniform path draws (shaders/lighting.glsl: the
// same operations in the same order, the lights' sum `precise`), keep uniforms
// for values a constant cannot hold exactly, choose in `automatic` by the work and by what
// the renderer drew recently, and keep its program cache bounded.
#include <gtest/gtest.h>

#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <string>
#include <vector>

#include "gl_fixture.hpp"

namespace shadepipe {
namespace {

using testing::difference;

/// Eight lights: 4 point with attenuation, 2 spots (one with exponent 0), 2 parallel; and
/// emission: every branch of shaders/lighting.glsl has a constant to fold.
Scene all_lights_scene(int size) {
  Scene s = default_scene();
  s.width = s.height = size;
  s.global_ambient = {0.1, 0.1, 0.1};
  s.lights.clear();
  for (int i = 0; i < 4; ++i) {
    Light l;
    l.position = {i % 2 ? 2.0 : -2.0, i / 2 ? 2.0 : -2.0, 2.0, 1.0};
    l.ambient = {0.05, 0.0, 0.0};
    l.diffuse = {0.4, 0.45, 0.5};
    l.specular = {0.5, 0.5, 0.5};
    l.attenuation = {1.0, 0.1, 0.01};
    s.lights.push_back(l);
  }
  for (int i = 0; i < 2; ++i) {
    Light l;
    l.position = {0.0, i ? -3.0 : 3.0, 3.0, 1.0};
    l.diffuse = l.specular = {0.5, 0.5, 0.5};
    l.spot = Spot{{0.0, i ? 3.0 : -3.0, -3.0}, 20.0, i ? 0.0 : 8.0};
    s.lights.push_back(l);
  }
  for (double x : {0.7071067811865475, -0.7071067811865475}) {
    Light parallel;
    parallel.position = {x, 0.0, 0.7071067811865475, 0.0};
    parallel.diffuse = parallel.specular = {0.3, 0.3, 0.3};
    s.lights.push_back(parallel);
  }
  Material m;
  m.emission = {0.02, 0.0, 0.05};
  m.shininess = 40.0;
  s.materials["default"] = m;
  return s;
}

RendererOptions options(InlineLighting inline_lighting) {
  RendererOptions o;
  o.inline_lighting = inline_lighting;
  return o;
}

struct Pair {
  RenderOutput uniforms, constants;
};

Pair render_both(Context& ctx, const Scene& scene) {
  Renderer never(ctx, options(InlineLighting::never));
  Renderer always(ctx, options(InlineLighting::always));
  auto a = never.render(scene);
  auto b = always.render(scene);
  EXPECT_TRUE(a) << a.error().message;
  EXPECT_TRUE(b) << b.error().message;
  if (!a || !b) return {};
  return {std::move(a).value(), std::move(b).value()};
}

TEST(InlineLighting, ConstantsDrawWhatUniformsDraw) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  for (Shading shading : {Shading::phong, Shading::gouraud, Shading::flat}) {
    for (Reflection reflection : {Reflection::blinn_phong, Reflection::phong}) {
      for (bool exact : {false, true}) {
        Scene scene = all_lights_scene(192);
        scene.shading = shading;
        scene.reflection = reflection;
        scene.msaa = exact ? 4 : 1;
        std::get<SphereMesh>(scene.objects[0].mesh).exact = exact;
        const Pair p = render_both(*ctx, scene);
        ASSERT_FALSE(p.uniforms.image.rgba.empty());
        const std::string what = std::string(shading == Shading::phong     ? "phong"
                                             : shading == Shading::gouraud ? "gouraud"
                                                                           : "flat") +
                                 (reflection == Reflection::phong ? "/phong" : "/blinn") +
                                 (exact ? "/exact" : "");
        EXPECT_EQ(p.uniforms.stats.inlined_draws, 0) << what;
        EXPECT_EQ(p.constants.stats.inlined_draws, 1) << what;
        // Not a level apart anywhere: the two paths give the same bits.
        const auto d = difference(p.uniforms.image, p.constants.image, 0);
        EXPECT_EQ(d.over, 0u) << what << ": largest difference " << d.max;
      }
    }
  }
}

TEST(InlineLighting, ValuesAConstantCannotHoldStayUniforms) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  struct Case {
    const char* what;
    void (*change)(Scene&);
  };
  const Case cases[] = {
      {"a light at 1e20",
       [](Scene& s) {
         s.lights[0].position = {1e20, 1e20, 1e20, 1.0};
       }},
      {"a diffuse colour past float's range (1e39)",
       [](Scene& s) {
         s.lights[1].diffuse = {1e39, 0.0, 0.0};
       }},
      {"a subnormal specular colour (1e-40)",
       [](Scene& s) {
         s.materials["default"].specular = {1e-40, 1.0, 1.0};
       }},
      {"an attenuation of 1e-13",
       [](Scene& s) {
         s.lights[2].attenuation = {1.0, 1e-13, 0.0};
       }},
  };
  for (const Case& c : cases) {
    Scene scene = all_lights_scene(64);
    c.change(scene);
    const Pair p = render_both(*ctx, scene);
    ASSERT_FALSE(p.uniforms.image.rgba.empty()) << c.what;
    EXPECT_EQ(p.constants.stats.inlined_draws, 0) << c.what;
    // The same program on both sides: the same bytes.
    EXPECT_EQ(p.uniforms.image.rgba, p.constants.image.rgba) << c.what;
  }
}

TEST(InlineLighting, AutomaticInlinesOnlyLargePerFragmentWork) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);  // InlineLighting::automatic
  struct Case {
    int size;
    std::size_t lights;
    Shading shading;
    int inlined;
  };
  // width x height x lights against 2^21 (RendererOptions::inline_lighting).
  const Case cases[] = {
      {1024, 2, Shading::phong, 1},    // 2^21: inlined
      {512, 8, Shading::phong, 1},     // 2^21
      {1024, 1, Shading::phong, 0},    // 2^20
      {512, 7, Shading::phong, 0},     // just under
      {1024, 8, Shading::gouraud, 0},  // per vertex: only with `always`
      {1024, 8, Shading::flat, 0},
  };
  for (const Case& c : cases) {
    Scene scene = all_lights_scene(c.size);
    scene.lights.resize(c.lights);
    scene.shading = c.shading;
    auto out = renderer.render(scene);
    ASSERT_TRUE(out) << out.error().message;
    EXPECT_EQ(out->stats.inlined_draws, c.inlined)
        << c.size << "x" << c.size << " with " << c.lights << " lights";
  }
}

TEST(InlineLighting, AutomaticCompilesInValuesOnceTheirRepeatsPayForIt) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  // 256 x 256 x 8 lights = 2^19 a frame: the 2^21 that pays for a compile at the 4th.
  const Scene small = all_lights_scene(256);
  Scene other = small;
  other.materials["default"].shininess = 41.0;
  struct Step {
    const Scene* scene;
    int inlined;
  };
  const Step steps[] = {
      {&small, 0}, {&small, 0}, {&small, 0}, {&small, 1},  // 4 x 2^19: compiled in
      {&other, 0},                                         // other values start from nothing
      {&small, 1},                                         // still paid for
      {&other, 0}, {&other, 0}, {&other, 1},
  };
  std::vector<Image> images;
  for (const Step& step : steps) {
    auto out = renderer.render(*step.scene);
    ASSERT_TRUE(out) << out.error().message;
    EXPECT_EQ(out->stats.inlined_draws, step.inlined) << "step " << images.size();
    // Compiles: the uniform program at the first step (every value set shares it), and each
    // value set's constants once they are paid for.
    const std::size_t n = images.size();
    EXPECT_EQ(out->stats.shader_misses, n == 0 || n == 3 || n == 8 ? 1 : 0) << "step " << n;
    images.push_back(out->image);
  }
  // Uniforms against constants: the image never depends on what the renderer drew before.
  EXPECT_EQ(images[0].rgba, images[3].rgba);
  EXPECT_EQ(images[3].rgba, images[5].rgba);
  EXPECT_EQ(images[4].rgba, images[8].rgba);
}

TEST(InlineLighting, AutomaticAsksForTheWorkOnceForEveryProgram) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  auto two_spheres = [](std::size_t lights, bool same_material) {
    Scene scene = all_lights_scene(1024);
    scene.lights.resize(lights);
    Material other = scene.materials["default"];
    other.diffuse = {0.2, 0.7, 0.3, 1.0};
    scene.materials["other"] = other;
    scene.objects[0].model = compose_transform({-1.0, 0.0, 0.0}, {0, 1, 0}, 0, {0.5, 0.5, 0.5});
    Object second = scene.objects[0];
    second.name = "second";
    second.model = compose_transform({1.0, 0.0, 0.0}, {0, 1, 0}, 0, {0.5, 0.5, 0.5});
    if (!same_material) second.material = "other";
    scene.objects.push_back(second);
    return scene;
  };
  struct Case {
    std::size_t lights;
    bool same_material;
    int inlined;
  };
  const Case cases[] = {
      {2, true, 2},   // 2^21 of work, one program for both
      {2, false, 0},  // 2^21 for two programs: not worth two compiles
      {4, false, 2},  // 2^22 for two programs
  };
  for (const Case& c : cases) {
    auto out = renderer.render(two_spheres(c.lights, c.same_material));
    ASSERT_TRUE(out) << out.error().message;
    EXPECT_EQ(out->stats.inlined_draws, c.inlined)
        << c.lights << " lights, " << (c.same_material ? "one material" : "two materials");
  }
  // Nine materials: more programs than `auto` compiles for one frame (8), although
  // 2048x2048 with 8 lights is work enough for 16.
  Scene many = all_lights_scene(2048);
  for (int i = 0; i < 9; ++i) {
    Material m = many.materials["default"];
    m.diffuse = {0.1 * i, 0.5, 0.3, 1.0};
    const std::string name = "m" + std::to_string(i);
    many.materials[name] = m;
    Object o = many.objects[0];
    o.name = name;
    o.material = name;
    o.model = compose_transform({-1.6 + 0.4 * i, 0.0, 0.0}, {0, 1, 0}, 0, {0.15, 0.15, 0.15});
    many.objects.push_back(o);
  }
  many.objects.erase(many.objects.begin());
  auto capped = renderer.render(many);
  ASSERT_TRUE(capped) << capped.error().message;
  EXPECT_EQ(capped->stats.inlined_draws, 0);
  many.objects.pop_back();  // eight materials: inlined
  auto eight = renderer.render(many);
  ASSERT_TRUE(eight) << eight.error().message;
  EXPECT_EQ(eight->stats.inlined_draws, 8);

  // A second object with its own shaders needs no built-in program.
  Scene scene = two_spheres(2, false);
  CustomShaders white;
  white.vertex =
      "#version 330 core\nin vec4 aPosition;\nuniform mat4 uModelView, uProjection;\n"
      "void main() { gl_Position = uProjection * uModelView * aPosition; }\n";
  white.fragment = "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n";
  scene.objects[1].shaders = white;
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_EQ(out->stats.inlined_draws, 1);
}

TEST(InlineLighting, EveryNewSetOfValuesIsDrawnWithItsOwnValues) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer always(*ctx, options(InlineLighting::always));
  Renderer never(*ctx, options(InlineLighting::never));
  // More distinct value sets than the renderer keeps programs for (64), so that the bound
  // drops programs while rendering goes on; each image must show its own colour.
  for (int i = 0; i < 80; ++i) {
    Scene scene = default_scene();
    scene.width = scene.height = 32;
    scene.lights[0].diffuse = {i / 80.0, 0.5, 1.0 - i / 80.0};
    auto a = always.render(scene);
    auto b = never.render(scene);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->stats.inlined_draws, 1);
    EXPECT_EQ(a->image.rgba, b->image.rgba) << "value set " << i;
    EXPECT_LE(always.cached_programs(), 64u + 1u) << "value set " << i;
  }
  // Back to the first values after the bound dropped their program: compiled again.
  Scene scene = default_scene();
  scene.width = scene.height = 32;
  scene.lights[0].diffuse = {0.0, 0.5, 1.0};
  auto again = always.render(scene);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->stats.shader_misses, 1);
}

TEST(InlineLighting, TheSameSceneGivesTheSameBytes) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  const Scene scene = all_lights_scene(128);
  Renderer first(*ctx, options(InlineLighting::always));
  auto a = first.render(scene);
  auto b = first.render(scene);  // the cached program
  Renderer second(*ctx, options(InlineLighting::always));
  auto c = second.render(scene);  // compiled again
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(b->stats.shader_hits, 1);
  EXPECT_EQ(a->image.rgba, b->image.rgba);
  EXPECT_EQ(a->image.rgba, c->image.rgba);
}

}  // namespace
}  // namespace shadepipe
