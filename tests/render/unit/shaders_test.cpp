// Custom shaders without GL: the #version reader and the profile it picks, info logs of three
// driver families turned into located diagnostics, the model matrix split into the
// lecture's translate / rotate / scale, the documented interface's values, and the check of
// request values against declared uniform types.
#include <gtest/gtest.h>

#include <shadepipe/shader_diagnostics.hpp>
#include <shadepipe/shaders.hpp>

#include "program/custom_interface.hpp"
#include "scene/frame.hpp"

namespace shadepipe {
namespace {

TEST(GlslVersion, ReadsTheDirectiveAfterCommentsAndBlankLines) {
  const GlslVersion v =
      glsl_version("// a student's shader\n\n/* block\n comment */\n#version 330 core\n");
  EXPECT_TRUE(v.explicit_directive);
  EXPECT_EQ(v.number, 330);
  EXPECT_EQ(v.line, 5);
  EXPECT_FALSE(v.compatibility);
  EXPECT_FALSE(v.es);
  EXPECT_EQ(glsl_version("  #  version 150 compatibility\n").compatibility, true);
  EXPECT_EQ(glsl_version("#version 300 es\nprecision mediump float;").es, true);
  EXPECT_EQ(glsl_version("#version 100\n").es, true);
  const GlslVersion none = glsl_version("attribute vec4 aPosition;\n#version 330\n");
  EXPECT_FALSE(none.explicit_directive);
  EXPECT_EQ(none.number, 110);
}

TEST(GlslVersion, ChoosesTheProfileToFit) {
  EXPECT_EQ(required_profile("void main() { gl_FragColor = vec4(1.0); }"),
            GlProfile::compatibility);
  EXPECT_EQ(required_profile("#version 110\n"), GlProfile::compatibility);
  EXPECT_EQ(required_profile("#version 130\n"), GlProfile::compatibility);
  EXPECT_EQ(required_profile("#version 140\n"), GlProfile::core);
  EXPECT_EQ(required_profile("#version 150 compatibility\n"), GlProfile::compatibility);
  EXPECT_EQ(required_profile("#version 460 core\n"), GlProfile::core);
  EXPECT_EQ(required_profile("#version 300 es\n"), GlProfile::core);
  CustomShaders s;
  s.vertex = "#version 330 core\n";
  s.fragment = "#version 120\n";
  EXPECT_EQ(required_profile(s), GlProfile::compatibility);
  s.fragment = "#version 330 core\n";
  EXPECT_EQ(required_profile(s), GlProfile::core);
}

TEST(InfoLog, Mesa) {
  const auto d = parse_info_log(
      "0:12(5): error: `foo' undeclared\n0:3(10): warning: unused variable\n"
      "0:7(1): preprocessor error: syntax error, unexpected NEWLINE\n");
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0].line, 12);
  EXPECT_EQ(d[0].column, 5);
  EXPECT_EQ(d[0].severity, "error");
  EXPECT_EQ(d[0].message, "`foo' undeclared");
  EXPECT_EQ(d[1].severity, "warning");
  EXPECT_EQ(d[2].line, 7);
  EXPECT_EQ(d[2].severity, "error");
}

TEST(InfoLog, NvidiaAndGlslang) {
  const auto nv = parse_info_log("0(14) : error C1008: undefined variable \"x\"\n");
  ASSERT_EQ(nv.size(), 1u);
  EXPECT_EQ(nv[0].line, 14);
  EXPECT_EQ(nv[0].column, 0);
  EXPECT_EQ(nv[0].message, "undefined variable \"x\"");
  const auto gl = parse_info_log("ERROR: 0:9: 'y' : undeclared identifier\nWARNING: 0:2: x\n");
  ASSERT_EQ(gl.size(), 2u);
  EXPECT_EQ(gl[0].line, 9);
  EXPECT_EQ(gl[0].message, "'y' : undeclared identifier");
  EXPECT_EQ(gl[1].severity, "warning");
}

TEST(InfoLog, LinkErrorsAndOffsets) {
  const auto link = parse_info_log(
      "error: fragment shader input `vColor' has no matching output in the previous stage\n");
  ASSERT_EQ(link.size(), 1u);
  EXPECT_EQ(link[0].line, 0);
  EXPECT_EQ(link[0].message,
            "fragment shader input `vColor' has no matching output in the previous stage");
  // Two prepended lines are mapped out; a line inside them has no line in the caller's file.
  const auto shifted = parse_info_log("0:5(2): error: a\n0:1(1): error: b\n", 2);
  EXPECT_EQ(shifted[0].line, 3);
  EXPECT_EQ(shifted[1].line, 0);
  EXPECT_EQ(shifted[1].column, 0);
}

TEST(Interface, DecomposesTranslateRotateScale) {
  const glm::dmat4 m = compose_transform({1, 2, 3}, {0, 0, 1}, 90, {2, 3, 4});
  const detail::TrsMatrices trs = detail::decompose_model(m);
  const glm::dmat4 product = trs.translate * trs.rotate * trs.scale;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(product[c][r], m[c][r], 1e-12);
  EXPECT_NEAR(trs.scale[0][0], 2, 1e-12);
  EXPECT_NEAR(trs.scale[1][1], 3, 1e-12);
  EXPECT_NEAR(trs.scale[2][2], 4, 1e-12);
  EXPECT_NEAR(trs.rotate[0][1], 1, 1e-12);  // x goes to y under 90 degrees about z
  EXPECT_EQ(trs.translate[3], glm::dvec4(1, 2, 3, 1));
  // A shear cannot be split: rotate takes the whole linear part, the product still holds.
  glm::dmat4 shear(1.0);
  shear[1][0] = 0.5;
  const detail::TrsMatrices s = detail::decompose_model(shear);
  EXPECT_EQ(s.scale, glm::dmat4(1.0));
  EXPECT_EQ(s.translate * s.rotate * s.scale, shear);
  // A mirror goes into the scale; rotate stays a rotation.
  const detail::TrsMatrices mirror =
      detail::decompose_model(compose_transform({}, {0, 1, 0}, 0, {-1, 1, 1}));
  EXPECT_GT(glm::determinant(glm::dmat3(mirror.rotate)), 0.0);
  EXPECT_EQ(mirror.scale[0][0], -1.0);
}

struct InterfaceFixture : ::testing::Test {
  Scene scene = default_scene();
  detail::Frame frame;
  detail::DrawInputs draw;
  void SetUp() override {
    scene.lights.push_back(Light{});
    scene.lights[1].position = {0, 0, 1, 0};
    scene.lights[1].space = LightSpace::view;
    frame = detail::prepare_frame(scene).value();
    draw = {&scene, &frame, &frame.objects[0]};
  }
  detail::DeclaredUniform declared(const char* name, GLenum type, int size = 1) {
    detail::DeclaredUniform u;
    u.name = name;
    u.type = detail::glsl_type(type);
    u.size = size;
    u.array = size > 1;
    return u;
  }
};

TEST_F(InterfaceFixture, LectureNames) {
  std::string problem;
  auto v = detail::interface_value(declared("uView", GL_FLOAT_MAT4), draw, 1, problem);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->values.size(), 16u);
  EXPECT_DOUBLE_EQ(v->values[14], -3.0);  // the camera at z = 3: view translates by -3
  // light_position is world space: light 0 as given, light 1 (view space, direction +z)
  // carried into the world.
  v = detail::interface_value(declared("light_position", GL_FLOAT_VEC4, 2), draw, 2, problem);
  ASSERT_TRUE(v);
  ASSERT_EQ(v->values.size(), 8u);
  EXPECT_EQ(std::vector<double>(v->values.begin(), v->values.begin() + 4),
            (std::vector<double>{2, 2, 2, 1}));
  EXPECT_DOUBLE_EQ(v->values[6], 1.0);
  EXPECT_DOUBLE_EQ(v->values[7], 0.0);
  v = detail::interface_value(declared("material_diffuse", GL_FLOAT_VEC4), draw, 1, problem);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->values, (std::vector<double>{0.8, 0.3, 0.3, 1.0}));
  v = detail::interface_value(declared("material_diffuse", GL_FLOAT_VEC3), draw, 1, problem);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->values.size(), 3u);
  v = detail::interface_value(declared("light_att", GL_FLOAT_VEC3), draw, 1, problem);
  EXPECT_EQ(v->values, (std::vector<double>{1, 0, 0}));
  // A known name with an unsuitable type is a problem, not a value.
  EXPECT_FALSE(detail::interface_value(declared("uView", GL_FLOAT_VEC4), draw, 1, problem));
  EXPECT_NE(problem.find("declared vec4"), std::string::npos);
  EXPECT_FALSE(detail::interface_value(declared("uUnknown", GL_FLOAT), draw, 1, problem));
  EXPECT_TRUE(problem.empty());
}

TEST_F(InterfaceFixture, ModernNames) {
  std::string problem;
  auto v =
      detail::interface_value(declared("uLights[1].position", GL_FLOAT_VEC4), draw, 4, problem);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->values, (std::vector<double>{0, 0, 1, 0}));  // eye space
  v = detail::interface_value(declared("uLights[0].position", GL_FLOAT_VEC4), draw, 4, problem);
  EXPECT_DOUBLE_EQ(v->values[2], -1.0);  // (2, 2, 2) seen from (0, 0, 3)
  v = detail::interface_value(declared("uLights[3].diffuse", GL_FLOAT_VEC3), draw, 4, problem);
  EXPECT_EQ(v->values, (std::vector<double>{0, 0, 0}));  // no such light: zero
  v = detail::interface_value(declared("uLightCount", GL_INT), draw, 4, problem);
  EXPECT_EQ(v->values, (std::vector<double>{2}));
  v = detail::interface_value(declared("uLightCount", GL_INT), draw, 1, problem);
  EXPECT_EQ(v->values, (std::vector<double>{1}));  // capped by what the program can take
  v = detail::interface_value(declared("uLights[0].spotCosCutoff", GL_FLOAT), draw, 4, problem);
  EXPECT_EQ(v->values, (std::vector<double>{-1}));
  v = detail::interface_value(declared("uCameraPosition", GL_FLOAT_VEC3), draw, 1, problem);
  EXPECT_EQ(v->values, (std::vector<double>{0, 0, 3}));
  v = detail::interface_value(declared("uNormalMatrix", GL_FLOAT_MAT3), draw, 1, problem);
  EXPECT_EQ(v->values.size(), 9u);
  EXPECT_EQ(detail::light_capacity({declared("uLights[5].position", GL_FLOAT_VEC4)}), 6);
  EXPECT_EQ(detail::light_capacity({declared("light_diffuse", GL_FLOAT_VEC3, 3)}), 3);
  EXPECT_EQ(detail::light_capacity({declared("light_position", GL_FLOAT_VEC4)}), 1);
}

TEST_F(InterfaceFixture, RequestValuesAgainstDeclaredTypes) {
  const auto check = [&](UniformValue v, const detail::DeclaredUniform& u, bool element = false) {
    int elements = 0;
    return detail::check_uniform_value(v, u, element, elements);
  };
  const UniformValue half{UniformValue::Kind::number, {0.5}};
  const UniformValue three{UniformValue::Kind::number, {1, 2, 3}};
  const UniformValue yes{UniformValue::Kind::boolean, {1}};
  EXPECT_EQ(check(half, declared("u", GL_FLOAT)), "");
  EXPECT_EQ(check(three, declared("u", GL_FLOAT_VEC3)), "");
  EXPECT_EQ(check(yes, declared("u", GL_BOOL)), "");
  EXPECT_EQ(check(half, declared("u", GL_BOOL)), "");  // glUniform1f on a bool is allowed
  EXPECT_NE(check(half, declared("u", GL_INT)).find("not a 32-bit integer"), std::string::npos);
  EXPECT_NE(check(three, declared("u", GL_FLOAT_VEC4)).find("declared vec4 (4 values)"),
            std::string::npos);
  EXPECT_NE(check(yes, declared("u", GL_FLOAT)).find("booleans"), std::string::npos);
  EXPECT_NE(
      check({UniformValue::Kind::number, {-1}}, declared("u", GL_UNSIGNED_INT)).find("unsigned"),
      std::string::npos);
  EXPECT_NE(check(half, declared("u", GL_SAMPLER_2D)).find("sampler"), std::string::npos);
  EXPECT_EQ(check(three, declared("u", GL_FLOAT, 3)), "");       // a whole float[3]
  EXPECT_EQ(check(half, declared("u", GL_FLOAT, 3), true), "");  // one element
  EXPECT_NE(check(three, declared("u", GL_FLOAT, 3), true), "");
  int elements = 0;
  EXPECT_EQ(detail::check_uniform_value({UniformValue::Kind::number, std::vector<double>(16, 1)},
                                        declared("m", GL_FLOAT_MAT4), false, elements),
            "");
  EXPECT_EQ(elements, 1);
}

TEST(Interface, PointerTokens) {
  EXPECT_EQ(detail::pointer_token("uLights[0].position"), "uLights[0].position");
  EXPECT_EQ(detail::pointer_token("a/b~c"), "a~1b~0c");
}

}  // namespace
}  // namespace shadepipe
