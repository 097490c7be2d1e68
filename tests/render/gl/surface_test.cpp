// GL tier: what the built-in model does with a mesh's colours and texture coordinates, a
// material's diffuse texture and the scene's exposure, checked against values computed by
// hand. The scenes are a quad or a triangle facing an orthographic camera and lit head-on by
// one parallel light, so that the model reduces to kd * colour * texel (ndotl = 1): every
// expected pixel is a product of the inputs.
#include <gtest/gtest.h>

#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <array>
#include <cmath>
#include <memory>
#include <string>

#include "gl_fixture.hpp"

namespace shadepipe {
namespace {

constexpr int kSize = 64;

/// A 64x64 orthographic view of the square [-1, 1]^2 at z = 0, lit head-on by one white
/// parallel light without ambient or specular; the default material is white diffuse only.
Scene head_on_scene() {
  Scene s;
  s.width = s.height = kSize;
  s.background = {0.0, 0.0, 0.0, 1.0};
  s.camera.eye = {0.0, 0.0, 3.0};
  s.camera.target = {0.0, 0.0, 0.0};
  s.camera.projection = Projection::orthographic;
  s.camera.ortho_height = 2.0;
  Light l;
  l.position = {0.0, 0.0, 1.0, 0.0};
  l.ambient = {0.0, 0.0, 0.0};
  l.specular = {0.0, 0.0, 0.0};
  s.lights.push_back(l);
  Material m;
  m.ambient = {0.0, 0.0, 0.0};
  m.diffuse = {1.0, 1.0, 1.0, 1.0};
  m.specular = {0.0, 0.0, 0.0};
  s.materials["default"] = m;
  return s;
}

/// The screen-filling quad: top-left, top-right, bottom-left, bottom-right, with normals
/// towards the camera and, when asked, texture coordinates (0, 0) at the top left.
InlineMesh quad(bool texcoords) {
  InlineMesh q;
  q.positions = {-1, 1, 0, 1, 1, 0, -1, -1, 0, 1, -1, 0};
  q.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  q.indices = {0, 2, 1, 1, 2, 3};
  if (texcoords) q.texcoords = {0, 0, 1, 0, 0, 1, 1, 1};
  return q;
}

Object object_of(MeshSource mesh, const std::string& material = "default") {
  Object o;
  o.name = "quad";
  o.mesh = std::move(mesh);
  o.material = material;
  return o;
}

/// 2x2 texels, top row first: red, green / blue, white (opaque), nearest, no mipmaps.
Texture checker() {
  Texture t;
  t.image = std::make_shared<const Image>(
      Image{2, 2, {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255}});
  t.mag_filter = t.min_filter = TextureFilter::nearest;
  t.mipmaps = false;
  return t;
}

void expect_pixel(const Image& img, int x, int y, std::array<int, 4> want, int tolerance,
                  const std::string& what) {
  const std::uint8_t* p = img.pixel(x, y);
  for (int c = 0; c < 4; ++c)
    EXPECT_LE(std::abs(p[c] - want[c]), tolerance)
        << what << ": pixel " << x << "," << y << " channel " << c << " is " << int(p[c])
        << ", expected " << want[c];
}

class SurfaceTest : public ::testing::TestWithParam<Shading> {};

std::string shading_name(const ::testing::TestParamInfo<Shading>& info) {
  return info.param == Shading::phong     ? "phong"
         : info.param == Shading::gouraud ? "gouraud"
                                          : "flat";
}

TEST_P(SurfaceTest, VertexColoursModulateTheDiffuseColour) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.shading = GetParam();
  scene.materials["default"].diffuse = {0.5, 1.0, 1.0, 1.0};
  InlineMesh q = quad(false);
  for (int v = 0; v < 4; ++v) q.colors.insert(q.colors.end(), {0.8, 0.4, 0.6, 1.0});
  scene.objects.push_back(object_of(q));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  // kd * colour: (0.5 * 0.8, 0.4, 0.6) = (102, 102, 153) everywhere.
  for (int y : {1, 32, 62})
    for (int x : {1, 32, 62}) expect_pixel(out->image, x, y, {102, 102, 153, 255}, 1, "colours");
  EXPECT_TRUE(out->warnings.empty());
}

TEST_P(SurfaceTest, VertexColoursModulateTheAmbientColourToo) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.shading = GetParam();
  scene.lights.clear();
  scene.global_ambient = {1.0, 1.0, 1.0};
  scene.materials["default"].ambient = {0.5, 0.5, 0.5};
  InlineMesh q = quad(false);
  for (int v = 0; v < 4; ++v) q.colors.insert(q.colors.end(), {1.0, 0.2, 0.6, 1.0});
  scene.objects.push_back(object_of(q));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  // ka * colour * G = (0.5, 0.1, 0.3).
  expect_pixel(out->image, 32, 32, {128, 26, 77, 255}, 1, "ambient");
}

TEST_P(SurfaceTest, VertexColoursInterpolateAcrossATriangle) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.shading = GetParam();
  InlineMesh t;
  // Pixel centres of (8, 56), (56, 56) and (32, 8) in NDC: the corners of the triangle.
  const auto ndc = [](int px) { return (px + 0.5) / 32.0 - 1.0; };
  t.positions = {ndc(8), -ndc(56), 0, ndc(56), -ndc(56), 0, ndc(32), -ndc(8), 0};
  t.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  t.colors = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1};
  scene.objects.push_back(object_of(t));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  // At the centroid every corner weighs 1/3 (flat: the mean colour everywhere).
  expect_pixel(out->image, 32, 40, {85, 85, 85, 255}, 2, "centroid");
  if (GetParam() == Shading::flat) {
    expect_pixel(out->image, 12, 54, {85, 85, 85, 255}, 1, "flat near the red corner");
  } else {
    // Near the red corner red dominates: weights (1 - u - v) for red at pixel (12, 54).
    const std::uint8_t* p = out->image.pixel(12, 54);
    EXPECT_GT(p[0], 200);
    EXPECT_LT(p[1], 30);
    EXPECT_LT(p[2], 40);
  }
}

TEST_P(SurfaceTest, ANearestTextureShowsItsTexelsWhereTheCoordinatesPutThem) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.shading = GetParam();
  scene.textures["checker"] = checker();
  scene.materials["default"].diffuse_texture = "checker";
  scene.objects.push_back(object_of(quad(true)));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  const Image& img = out->image;
  // (0, 0) is the first texel of the image's top row: the top left of the quad.
  for (int d : {4, 28}) {
    expect_pixel(img, d, d, {255, 0, 0, 255}, 0, "top left: red");
    expect_pixel(img, 63 - d, d, {0, 255, 0, 255}, 0, "top right: green");
    expect_pixel(img, d, 63 - d, {0, 0, 255, 255}, 0, "bottom left: blue");
    expect_pixel(img, 63 - d, 63 - d, {255, 255, 255, 255}, 0, "bottom right: white");
  }
  EXPECT_TRUE(out->warnings.empty()) << out->warnings[0];

  // The transform moves the coordinates half a texture right (repeat wraps): the left half
  // now shows the right column.
  scene.materials["default"].diffuse_texture_transform[2][0] = 0.5;
  out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  expect_pixel(out->image, 4, 4, {0, 255, 0, 255}, 0, "shifted: top left now green");
  expect_pixel(out->image, 4, 59, {255, 255, 255, 255}, 0, "shifted: bottom left now white");
}

TEST_P(SurfaceTest, TextureTimesVertexColourTimesMaterial) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.shading = GetParam();
  scene.textures["checker"] = checker();
  scene.materials["default"].diffuse = {0.5, 0.5, 1.0, 1.0};
  scene.materials["default"].diffuse_texture = "checker";
  scene.materials["default"].specular = {1.0, 1.0, 1.0};
  scene.materials["default"].emission = {0.0, 0.0, 0.2};
  InlineMesh q = quad(true);
  for (int v = 0; v < 4; ++v) q.colors.insert(q.colors.end(), {1.0, 0.5, 0.5, 1.0});
  scene.objects.push_back(object_of(q));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  // Bottom right (white texel): kd * c = (0.5, 0.25, 0.5), plus emission 0.2 in blue. The
  // light's specular is 0, so the texture only ever meets the diffuse term.
  expect_pixel(out->image, 48, 48, {128, 64, 179, 255}, 1, "white texel");
  // Top left (red texel): (0.5, 0, 0) + emission.
  expect_pixel(out->image, 16, 16, {128, 0, 51, 255}, 1, "red texel");
}

INSTANTIATE_TEST_SUITE_P(Shadings, SurfaceTest,
                         ::testing::Values(Shading::phong, Shading::gouraud, Shading::flat),
                         shading_name);

TEST(Surface, TheSameRequestHitsTheTextureCacheAndGivesTheSameBytes) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.textures["checker"] = checker();
  scene.materials["default"].diffuse_texture = "checker";
  scene.objects.push_back(object_of(quad(true)));
  auto first = renderer.render(scene);
  ASSERT_TRUE(first) << first.error().message;
  // Another copy of the same image: found by content.
  scene.textures["checker"] = checker();
  auto second = renderer.render(scene);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(second->stats.upload_ms, 0.0);
  EXPECT_EQ(first->image.rgba, second->image.rgba);
}

TEST(Surface, ATextureOnAMeshWithoutCoordinatesIsSampledAtTheOriginWithAWarning) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.textures["checker"] = checker();
  scene.materials["default"].diffuse_texture = "checker";
  scene.objects.push_back(object_of(quad(false)));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  expect_pixel(out->image, 48, 48, {255, 0, 0, 255}, 0, "texel (0, 0) everywhere");
  ASSERT_EQ(out->warnings.size(), 1u);
  EXPECT_EQ(out->warnings[0],
            "object 0 (\"quad\") has material \"default\" with the diffuse texture \"checker\", "
            "but its mesh has no texture coordinates: the texture is sampled at (0, 0) (after "
            "its transform), one colour for the whole object; give the mesh \"texcoords\"");
}

TEST(Surface, ATextureNothingReadsIsSaidToBeUnused) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.textures["spare"] = checker();
  scene.objects.push_back(object_of(quad(false)));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  ASSERT_EQ(out->warnings.size(), 1u);
  EXPECT_EQ(out->warnings[0],
            "texture \"spare\" (/textures/spare) is read by no material of an object drawn with "
            "the built-in model and by no sampler of that name: it is not used");
}

TEST(Surface, ATextureLargerThanTheContextAllowsIsALimitNamingIt) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  Texture wide;
  wide.image = std::make_shared<const Image>(
      Image{1 << 16, 1, std::vector<std::uint8_t>(std::size_t{4} << 16, 255)});
  scene.textures["wide"] = wide;
  scene.materials["default"].diffuse_texture = "wide";
  scene.objects.push_back(object_of(quad(true)));
  auto out = renderer.render(scene);
  ASSERT_FALSE(out);
  EXPECT_EQ(out.error().code, ErrorCode::limit_exceeded);
  EXPECT_EQ(out.error().path, "/textures/wide");
  EXPECT_NE(out.error().message.find("GL_MAX_TEXTURE_SIZE"), std::string::npos);
}

TEST(Surface, AlphaOfColoursAndTexelsCountsOnlyWhereTheMaterialBlends) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.background = {0.0, 0.0, 0.0, 0.0};
  InlineMesh q = quad(false);
  for (int v = 0; v < 4; ++v) q.colors.insert(q.colors.end(), {1.0, 1.0, 1.0, 0.5});
  scene.objects.push_back(object_of(q));
  auto opaque = renderer.render(scene);
  ASSERT_TRUE(opaque) << opaque.error().message;
  expect_pixel(opaque->image, 32, 32, {255, 255, 255, 255}, 0, "opaque material");
  ASSERT_EQ(opaque->warnings.size(), 1u);
  EXPECT_NE(opaque->warnings[0].find("some of its vertex colours have alpha below 1"),
            std::string::npos)
      << opaque->warnings[0];

  // Material alpha 0.5 times vertex alpha 0.5 over a transparent background: alpha 0.25,
  // colour 0.25 (src-alpha blending of white).
  scene.materials["default"].diffuse.a = 0.5;
  auto blended = renderer.render(scene);
  ASSERT_TRUE(blended) << blended.error().message;
  expect_pixel(blended->image, 32, 32, {64, 64, 64, 64}, 1, "blended");
  EXPECT_TRUE(blended->warnings.empty());
}

TEST(Surface, CompiledInLightingDrawsColoursAndTexturesAsUniformsDo) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Scene scene = head_on_scene();
  scene.textures["checker"] = checker();
  scene.materials["default"].diffuse = {0.5, 0.5, 1.0, 1.0};
  scene.materials["default"].diffuse_texture = "checker";
  scene.exposure = 0.8;
  InlineMesh q = quad(true);
  for (int v = 0; v < 4; ++v) q.colors.insert(q.colors.end(), {1.0, 0.5, 0.5, 1.0});
  scene.objects.push_back(object_of(q));
  for (Shading shading : {Shading::phong, Shading::gouraud, Shading::flat}) {
    scene.shading = shading;
    RendererOptions always, never;
    always.inline_lighting = InlineLighting::always;
    never.inline_lighting = InlineLighting::never;
    Renderer a(*ctx, always), b(*ctx, never);
    auto inlined = a.render(scene);
    auto uniforms = b.render(scene);
    ASSERT_TRUE(inlined && uniforms);
    EXPECT_EQ(inlined->stats.inlined_draws, 1);
    EXPECT_LE(testing::difference(inlined->image, uniforms->image, 1).max, 1);
    expect_pixel(inlined->image, 48, 48, {102, 51, 102, 255}, 1, "white texel, exposure 0.8");
  }
}

TEST(Surface, AnExactSphereWithATextureRendersItsFirstTexel) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = head_on_scene();
  scene.camera.projection = Projection::perspective;
  scene.textures["checker"] = checker();
  scene.materials["default"].diffuse_texture = "checker";
  Object ball = object_of(SphereMesh{0.5, 32, 16, true});
  ball.name = "ball";
  scene.objects.push_back(ball);
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  // Head-on at the centre: kd * red texel * ndotl (1).
  expect_pixel(out->image, 32, 32, {255, 0, 0, 255}, 1, "sphere centre");
  EXPECT_EQ(out->image.pixel(0, 0)[0], 0);
  ASSERT_EQ(out->warnings.size(), 1u);
  EXPECT_NE(out->warnings[0].find("its mesh has no texture coordinates"), std::string::npos);
}

TEST(Surface, ExposureScalesTheShadedColour) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = default_scene();
  scene.width = scene.height = 64;
  auto full = renderer.render(scene);
  ASSERT_TRUE(full) << full.error().message;
  scene.exposure = 0.5;
  auto half = renderer.render(scene);
  ASSERT_TRUE(half) << half.error().message;
  EXPECT_EQ(half->stats.shader_misses, 1);  // its own variant
  int checked = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      const std::uint8_t* a = full->image.pixel(x, y);
      const std::uint8_t* b = half->image.pixel(x, y);
      for (int c = 0; c < 3; ++c) {
        if (a[c] == 255) continue;  // clamped at 1: its half is not known
        EXPECT_LE(std::abs(b[c] - a[c] / 2.0), 1.0) << x << "," << y << " channel " << c;
        ++checked;
      }
      EXPECT_EQ(b[3], 255);
    }
  }
  EXPECT_GT(checked, 3000);
  // The background is not shaded: it stays.
  EXPECT_EQ(half->image.pixel(0, 0)[0], full->image.pixel(0, 0)[0]);
  scene.exposure = 0.0;
  auto none = renderer.render(scene);
  ASSERT_TRUE(none) << none.error().message;
  expect_pixel(none->image, 32, 32, {0, 0, 0, 255}, 0, "exposure 0");
}

TEST(Surface, ExposureOneKeepsTheVeryProgramsOfBefore) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = default_scene();
  scene.width = scene.height = 32;
  ASSERT_TRUE(renderer.render(scene));
  scene.exposure = 1.0;
  auto again = renderer.render(scene);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->stats.shader_misses, 0);
  EXPECT_EQ(renderer.cached_programs(), 1u);
}

}  // namespace
}  // namespace shadepipe
