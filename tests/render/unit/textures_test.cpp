// Textures, samplers and GL error messages without GL: the sampler type table and its
// defaults, which scene texture a sampler reads and what the warnings say, a request
// uniform given to a sampler, the scene checks of textures and exposure, the shader
// variant preamble of the new features, and the GL error message builder.
#include <gtest/gtest.h>

#include <shadepipe/scene.hpp>

#include <cmath>
#include <limits>
#include <memory>

#include "program/samplers.hpp"
#include "program/shader_variant.hpp"
#include "renderer/draw_errors.hpp"

namespace shadepipe {
namespace {

using detail::SamplerSlot;
using detail::TexelKind;

SamplerSlot slot(const std::string& name, GLenum type) {
  SamplerSlot s;
  s.name = name;
  s.type = *detail::sampler_type(type);
  return s;
}

Texture one_texel() {
  Texture t;
  t.image = std::make_shared<const Image>(Image{1, 1, {10, 20, 30, 255}});
  return t;
}

TEST(SamplerTypes, EveryFamilyHasItsTargetAndKind) {
  const auto s1 = detail::sampler_type(GL_SAMPLER_1D);
  ASSERT_TRUE(s1);
  EXPECT_EQ(s1->name, "sampler1D");
  EXPECT_EQ(s1->target, GLenum(GL_TEXTURE_1D));
  EXPECT_EQ(s1->kind, TexelKind::floating);
  EXPECT_EQ(detail::sampler_type(GL_SAMPLER_CUBE)->target, GLenum(GL_TEXTURE_CUBE_MAP));
  EXPECT_EQ(detail::sampler_type(GL_SAMPLER_2D_SHADOW)->kind, TexelKind::shadow);
  EXPECT_EQ(detail::sampler_type(GL_SAMPLER_2D_SHADOW)->target, GLenum(GL_TEXTURE_2D));
  EXPECT_EQ(detail::sampler_type(GL_INT_SAMPLER_3D)->kind, TexelKind::signed_integer);
  EXPECT_EQ(detail::sampler_type(GL_UNSIGNED_INT_SAMPLER_BUFFER)->target,
            GLenum(GL_TEXTURE_BUFFER));
  EXPECT_EQ(detail::sampler_type(GL_SAMPLER_2D_MULTISAMPLE_ARRAY)->name, "sampler2DMSArray");
  EXPECT_EQ(detail::sampler_type(GL_SAMPLER_2D_RECT)->target, GLenum(GL_TEXTURE_RECTANGLE));
  // Images and plain types are not samplers.
  EXPECT_FALSE(detail::sampler_type(GL_IMAGE_2D));
  EXPECT_FALSE(detail::sampler_type(GL_FLOAT_VEC4));
}

TEST(SamplerTypes, DefaultsAreWhiteZeroOrLitDepth) {
  EXPECT_EQ(detail::default_texture_text(*detail::sampler_type(GL_SAMPLER_3D)),
            "opaque white (1, 1, 1, 1)");
  EXPECT_EQ(detail::default_texture_text(*detail::sampler_type(GL_UNSIGNED_INT_SAMPLER_2D)),
            "zero (0, 0, 0, 0)");
  EXPECT_NE(detail::default_texture_text(*detail::sampler_type(GL_SAMPLER_CUBE_SHADOW))
                .find("depth 1 compared with GL_LEQUAL"),
            std::string::npos);
}

TEST(SamplerTextures, ASamplerReadsTheSceneTextureOfItsNameWithoutAWarning) {
  Scene scene;
  scene.textures["uTex"] = one_texel();
  std::vector<std::string> warnings;
  EXPECT_EQ(detail::texture_for(slot("uTex", GL_SAMPLER_2D), scene, warnings),
            &scene.textures["uTex"]);
  EXPECT_TRUE(warnings.empty());
}

TEST(SamplerTextures, ASamplerWithoutATextureReadsTheDefaultAndSaysHowToGiveOne) {
  Scene scene;
  std::vector<std::string> warnings;
  EXPECT_EQ(detail::texture_for(slot("uRamp", GL_SAMPLER_1D), scene, warnings), nullptr);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0],
            "sampler \"uRamp\" (sampler1D) has no texture: it reads the default texture, opaque "
            "white (1, 1, 1, 1); give one with \"textures\": {\"uRamp\": {\"blob\": N}} in the "
            "request");
  // An array element is named with its index.
  warnings.clear();
  scene.textures["uTex"] = one_texel();
  EXPECT_EQ(detail::texture_for(slot("uTex[1]", GL_SAMPLER_2D), scene, warnings), nullptr);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("\"textures\": {\"uTex[1]\""), std::string::npos) << warnings[0];
}

TEST(SamplerTextures, ATextureForASamplerOfAnotherTypeIsNotBoundAndSaysSo) {
  Scene scene;
  scene.textures["uSky"] = one_texel();
  std::vector<std::string> warnings;
  EXPECT_EQ(detail::texture_for(slot("uSky", GL_SAMPLER_CUBE), scene, warnings), nullptr);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0],
            "texture \"uSky\" is a 2D image, but sampler \"uSky\" is declared samplerCube: only "
            "sampler2D reads a request's textures, so it reads the default texture, opaque "
            "white (1, 1, 1, 1)");
}

TEST(SamplerTextures, ARequestUniformForASamplerIsAnErrorPointingAtTextures) {
  CustomShaders shaders;
  shaders.path = "/objects/1/shaders";
  shaders.uniforms["uTex"] = UniformValue{};
  const std::vector<SamplerSlot> slots{slot("uTex[0]", GL_SAMPLER_2D),
                                       slot("uTex[1]", GL_SAMPLER_2D)};
  auto s = detail::check_sampler_uniforms(slots, shaders);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(s.error().path, "/objects/1/shaders/uniforms/uTex");
  EXPECT_EQ(s.error().message,
            "uniform \"uTex\" is a sampler (sampler2D): shadepipe gives every sampler a texture "
            "unit of its own; give its texture in \"textures\": {\"uTex[0]\": ...} instead of a "
            "value in \"uniforms\"");
  shaders.uniforms.clear();
  shaders.uniforms["uOther"] = UniformValue{};
  EXPECT_TRUE(detail::check_sampler_uniforms(slots, shaders));
}

TEST(SceneValidation, AMaterialMayOnlyNameATextureTheSceneHas) {
  Scene scene = default_scene();
  Material m;
  m.diffuse_texture = "checker";
  scene.materials["tiles"] = m;
  auto s = validate(scene);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(s.error().path, "/materials/tiles/texture");
  scene.textures["checker"] = one_texel();
  EXPECT_TRUE(validate(scene));
  scene.materials["tiles"].diffuse_texture_transform[2][0] = std::nan("");
  EXPECT_EQ(validate(scene).error().path, "/materials/tiles/texture");
}

TEST(SceneValidation, ATextureNeedsAnImageOfItsSize) {
  Scene scene = default_scene();
  scene.textures["empty"] = Texture{};
  auto s = validate(scene);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().path, "/textures/empty");
  EXPECT_EQ(s.error().message, "texture \"empty\" has no image");
  Texture ragged;
  ragged.image = std::make_shared<const Image>(Image{2, 2, {1, 2, 3, 4}});
  scene.textures["empty"] = ragged;
  EXPECT_EQ(validate(scene).error().path, "/textures/empty");
}

TEST(SceneValidation, ExposureIsFiniteAndNonNegative) {
  Scene scene = default_scene();
  scene.exposure = 0.0;
  EXPECT_TRUE(validate(scene));
  for (double bad : {-0.5, std::numeric_limits<double>::infinity(), std::nan("")}) {
    scene.exposure = bad;
    auto s = validate(scene);
    ASSERT_FALSE(s) << bad;
    EXPECT_EQ(s.error().path, "/exposure");
  }
}

TEST(ShaderVariant, NewFeaturesOnlyAddDefinesWhenOn) {
  const detail::FeatureKey plain;
  for (const char* d : {"SP_VERTEX_COLOR", "SP_DIFFUSE_TEXTURE", "SP_EXPOSURE"})
    EXPECT_EQ(plain.preamble().find(d), std::string::npos) << d;
  detail::FeatureKey key;
  key.vertex_color = key.diffuse_texture = key.exposure = true;
  const std::string p = key.preamble();
  EXPECT_EQ(p.substr(0, plain.preamble().size()), plain.preamble());
  EXPECT_NE(p.find("#define SP_VERTEX_COLOR 1\n"), std::string::npos);
  EXPECT_NE(p.find("#define SP_DIFFUSE_TEXTURE 1\n"), std::string::npos);
  EXPECT_NE(p.find("#define SP_EXPOSURE 1\n"), std::string::npos);
  EXPECT_EQ(key.name(), "phong/blinn/p0d0s0/spec/color/texture/exposure");
  EXPECT_LT(plain, key);
}

TEST(GlErrors, NameTheObjectTheStageAndTheLikelyCause) {
  const detail::GlSubject object{"/objects/2", "object 2 (\"teapot\")", true};
  Error e = detail::gl_stage_error({GL_INVALID_OPERATION}, detail::GlStage::draw, object);
  EXPECT_EQ(e.code, ErrorCode::gl_error);
  EXPECT_EQ(e.path, "/objects/2");
  EXPECT_EQ(e.message,
            "GL_INVALID_OPERATION at the draw of object 2 (\"teapot\") (custom shaders): likely "
            "two samplers of different types on one texture unit, a sampler reading an "
            "incomplete texture, or program state the driver cannot draw with (a geometry or "
            "tessellation stage expecting other primitives)");

  e = detail::gl_stage_error({GL_INVALID_VALUE, GL_OUT_OF_MEMORY}, detail::GlStage::upload,
                             {"/textures/big", "texture \"big\""});
  EXPECT_EQ(e.path, "/textures/big");
  EXPECT_EQ(e.message,
            "GL_INVALID_VALUE, GL_OUT_OF_MEMORY at the upload of texture \"big\": likely a size "
            "the driver refuses (an image or buffer too large for it, or empty); or the driver "
            "ran out of memory");

  e = detail::gl_stage_error({GL_INVALID_VALUE}, detail::GlStage::setup, {});
  EXPECT_EQ(e.path, "");
  EXPECT_EQ(e.message,
            "GL_INVALID_VALUE at the frame setup (state reset, line width, point size, clear): "
            "likely a line_width or point_size outside what this context supports");

  // A code with nothing better to say is still named, with its stage.
  e = detail::gl_stage_error({GL_INVALID_ENUM}, detail::GlStage::program,
                             {"/objects/0", "object 0", false});
  EXPECT_EQ(e.message, "GL_INVALID_ENUM at the program bind and uniforms of object 0");
  e = detail::gl_stage_error({0x1234}, detail::GlStage::draw, {"/objects/0", "object 0", false});
  EXPECT_EQ(e.message, "GL error 0x1234 at the draw of object 0");
}

}  // namespace
}  // namespace shadepipe
