// GL tier: samplers of custom programs never break a draw. A template that declares a
// sampler1D and a sampler2D (as the Angel-based course templates do) renders, in core and in
// compatibility GLSL; every sampler type reads its documented default; a request texture
// reaches the sampler of its name, texel for texel; a sampler array gets one unit per
// element.
#include <gtest/gtest.h>

#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <algorithm>
#include <array>
#include <memory>
#include <string>

#include "gl_fixture.hpp"

namespace shadepipe {
namespace {

constexpr int kSize = 32;

/// A screen-filling quad under an orthographic camera, drawn with `shaders`.
Scene quad_scene(const std::string& vertex, const std::string& fragment) {
  Scene s;
  s.width = s.height = kSize;
  s.camera.eye = {0.0, 0.0, 3.0};
  s.camera.projection = Projection::orthographic;
  s.camera.ortho_height = 2.0;
  InlineMesh q;
  q.positions = {-1, 1, 0, 1, 1, 0, -1, -1, 0, 1, -1, 0};
  q.indices = {0, 2, 1, 1, 2, 3};
  Object o;
  o.name = "quad";
  o.mesh = q;
  s.objects.push_back(o);
  CustomShaders shaders;
  shaders.vertex = vertex;
  shaders.fragment = fragment;
  shaders.path = "/shaders";
  s.shaders = shaders;
  return s;
}

/// Passes the position's xy as texture coordinates with (0, 0) at the top left.
constexpr const char* kVertex = R"(#version 330 core
in vec4 aPosition;
uniform mat4 uModelViewProjection;
out vec2 vUv;
void main() {
  vUv = vec2(aPosition.x * 0.5 + 0.5, 0.5 - aPosition.y * 0.5);
  gl_Position = uModelViewProjection * aPosition;
}
)";

/// The course template's pair: a 1D ramp and a 2D texture, both used.
constexpr const char* kTwoSamplers = R"(#version 330 core
in vec2 vUv;
uniform sampler1D uRamp;
uniform sampler2D uTex;
out vec4 fragColor;
void main() {
  fragColor = vec4(0.2, 0.4, 0.6, 1.0) * texture(uRamp, vUv.x) * texture(uTex, vUv);
}
)";

bool contains(const std::vector<std::string>& warnings, const std::string& part) {
  return std::any_of(warnings.begin(), warnings.end(),
                     [&](const std::string& w) { return w.find(part) != std::string::npos; });
}

std::string joined(const std::vector<std::string>& warnings) {
  std::string out;
  for (const std::string& w : warnings) out += w + "\n";
  return out;
}

Texture texels_2x2(std::vector<std::uint8_t> rgba) {
  Texture t;
  t.image = std::make_shared<const Image>(Image{2, 2, std::move(rgba)});
  t.mag_filter = t.min_filter = TextureFilter::nearest;
  t.mipmaps = false;
  return t;
}

TEST(Samplers, ASampler1DAndASampler2DInOneProgramRender) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  const Scene scene = quad_scene(kVertex, kTwoSamplers);
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  // Both read opaque white: the constant colour comes through everywhere.
  for (int y : {2, 16, 29})
    for (int x : {2, 16, 29}) {
      const std::uint8_t* p = out->image.pixel(x, y);
      EXPECT_EQ(p[0], 51);
      EXPECT_EQ(p[1], 102);
      EXPECT_EQ(p[2], 153);
      EXPECT_EQ(p[3], 255);
    }
  EXPECT_TRUE(contains(out->warnings, "sampler \"uRamp\" (sampler1D) has no texture"))
      << joined(out->warnings);
  EXPECT_TRUE(contains(out->warnings, "sampler \"uTex\" (sampler2D) has no texture"));
  EXPECT_TRUE(contains(out->warnings, "\"textures\": {\"uTex\": {\"blob\": N}}"));
  EXPECT_FALSE(contains(out->warnings, "\"uniforms\"")) << joined(out->warnings);
}

TEST(Samplers, TheAngelTemplateInCompatibilityGlslRendersToo) {
  ContextOptions options;
  options.backend = Backend::egl_surfaceless;
  options.profile = GlProfile::compatibility;
  auto ctx = Context::create(options);
  if (!ctx) {
    if (testing::require_gl()) FAIL() << ctx.error().message;
    GTEST_SKIP() << "no compatibility context";
  }
  Renderer renderer(*ctx.value());
  const Scene scene = quad_scene(R"(#version 120
attribute vec4 aPosition;
uniform mat4 uModelViewProjection;
varying vec2 vUv;
void main() {
  vUv = vec2(aPosition.x * 0.5 + 0.5, 0.5 - aPosition.y * 0.5);
  gl_Position = uModelViewProjection * aPosition;
}
)",
                                 R"(#version 120
varying vec2 vUv;
uniform sampler1D texMap1D;
uniform sampler2D texMap2D;
void main() {
  gl_FragColor = vec4(0.6, 0.4, 0.2, 1.0) * texture1D(texMap1D, vUv.x) * texture2D(texMap2D, vUv);
}
)");
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  const std::uint8_t* p = out->image.pixel(16, 16);
  EXPECT_EQ(p[0], 153);
  EXPECT_EQ(p[1], 102);
  EXPECT_EQ(p[2], 51);
}

TEST(Samplers, ARequestTextureReachesTheSamplerOfItsName) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = quad_scene(kVertex, R"(#version 330 core
in vec2 vUv;
uniform sampler2D uTex;
out vec4 fragColor;
void main() { fragColor = texture(uTex, vUv); }
)");
  scene.textures["uTex"] =
      texels_2x2({200, 10, 20, 255, 30, 210, 40, 255, 50, 60, 220, 255, 70, 80, 90, 255});
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  const std::array<std::array<int, 3>, 4> want{
      {{200, 10, 20}, {30, 210, 40}, {50, 60, 220}, {70, 80, 90}}};
  const int at[4][2] = {{4, 4}, {27, 4}, {4, 27}, {27, 27}};
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(out->image.pixel(at[i][0], at[i][1])[c], want[i][c])
          << "texel " << i << " channel " << c;
  EXPECT_TRUE(out->warnings.empty()) << joined(out->warnings);
}

TEST(Samplers, EachElementOfASamplerArrayHasItsOwnTexture) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = quad_scene(kVertex, R"(#version 330 core
in vec2 vUv;
uniform sampler2D uLayers[2];
out vec4 fragColor;
void main() { fragColor = texture(uLayers[0], vUv) + texture(uLayers[1], vUv); }
)");
  std::vector<std::uint8_t> red, blue;
  for (int i = 0; i < 4; ++i) {
    red.insert(red.end(), {100, 0, 0, 255});
    blue.insert(blue.end(), {0, 0, 100, 255});
  }
  scene.textures["uLayers[0]"] = texels_2x2(red);
  scene.textures["uLayers[1]"] = texels_2x2(blue);
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_EQ(out->image.pixel(16, 16)[0], 100);
  EXPECT_EQ(out->image.pixel(16, 16)[2], 100);
  EXPECT_TRUE(out->warnings.empty()) << joined(out->warnings);
}

class SamplerDefaults : public ::testing::TestWithParam<Backend> {};

TEST_P(SamplerDefaults, EverySamplerTypeReadsItsDefault) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx);
  const Scene scene = quad_scene(kVertex, R"(#version 400 core
in vec2 vUv;
uniform sampler3D uVolume;
uniform samplerCube uSky;
uniform sampler2DShadow uShadow;
uniform samplerCubeShadow uCubeShadow;
uniform sampler2DArray uLayers;
uniform sampler2DRect uRect;
uniform samplerBuffer uBuffer;
uniform sampler2DMS uMs;
uniform samplerCubeArray uSkies;
uniform isampler2D uInts;
uniform usampler3D uUints;
uniform isampler2DMSArray uMsInts;
out vec4 fragColor;
void main() {
  float white = texture(uVolume, vec3(vUv, 0.5)).r * texture(uSky, vec3(1.0, 0.0, 0.0)).g *
                texture(uLayers, vec3(vUv, 0.0)).b * texture(uRect, vec2(0.5)).a *
                texelFetch(uBuffer, 0).r * texelFetch(uMs, ivec2(0), 0).g *
                texture(uSkies, vec4(0.0, 1.0, 0.0, 0.0)).b;
  float lit = texture(uShadow, vec3(vUv, 0.5)) * texture(uCubeShadow, vec4(1.0, 0.0, 0.0, 0.5));
  float zero = float(texelFetch(uInts, ivec2(0), 0).r) + float(texelFetch(uUints, ivec3(0), 0).a) +
               float(texelFetch(uMsInts, ivec3(0), 0).g);
  fragColor = vec4(white, lit * 0.5, 0.25 + zero, 1.0);
}
)");
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  const std::uint8_t* p = out->image.pixel(16, 16);
  EXPECT_EQ(p[0], 255);
  EXPECT_EQ(p[1], 128);
  EXPECT_EQ(p[2], 64);
  EXPECT_TRUE(contains(out->warnings,
                       "sampler \"uShadow\" (sampler2DShadow) has no texture: it "
                       "reads the default texture, depth 1 compared with GL_LEQUAL"))
      << joined(out->warnings);
  EXPECT_TRUE(contains(out->warnings,
                       "sampler \"uUints\" (usampler3D) has no texture: it reads "
                       "the default texture, zero (0, 0, 0, 0)"));
  // A second render draws the same with the defaults it made the first time.
  auto again = renderer.render(scene);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->image.rgba, out->image.rgba);
}

// The defaults are made with uploads, a buffer texture and framebuffer clears (multisampled
// ones): each backend's driver does them its own way.
INSTANTIATE_TEST_SUITE_P(Backends, SamplerDefaults,
                         ::testing::Values(Backend::egl_surfaceless, Backend::osmesa),
                         [](const ::testing::TestParamInfo<Backend>& p) {
                           return p.param == Backend::osmesa ? "osmesa" : "egl_surfaceless";
                         });

TEST(Samplers, ARequestValueForASamplerIsRefusedWithTheWayToGiveItATexture) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = quad_scene(kVertex, kTwoSamplers);
  scene.shaders->uniforms["uTex"] = UniformValue{UniformValue::Kind::number, {1.0}};
  auto out = renderer.render(scene);
  ASSERT_FALSE(out);
  EXPECT_EQ(out.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(out.error().path, "/shaders/uniforms/uTex");
  EXPECT_NE(out.error().message.find("give its texture in \"textures\""), std::string::npos)
      << out.error().message;
}

TEST(Samplers, ExposureDoesNotScaleCustomProgramsAndSaysSo) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = quad_scene(kVertex, kTwoSamplers);
  scene.exposure = 0.5;
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_EQ(out->image.pixel(16, 16)[0], 51);
  EXPECT_TRUE(contains(out->warnings,
                       "\"exposure\" 0.5 scales the built-in model's colours only: objects drawn "
                       "with custom shaders are written as their programs compute them"))
      << joined(out->warnings);
}

}  // namespace
}  // namespace shadepipe
