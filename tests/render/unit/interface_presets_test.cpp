// The interface presets without GL (program/preset_interfaces.hpp, interface_names.hpp):
// which interfaces a program's declared names are detected as, the values of Angel's names
// (products of light and material, eye space) and LearnOpenGL's (world space, lights by
// type), the lights a program leaves out, and that every listed name has a value.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <shadepipe/scene.hpp>

#include "program/custom_interface.hpp"
#include "program/interface_names.hpp"
#include "program/preset_interfaces.hpp"
#include "scene/frame.hpp"

namespace shadepipe {
namespace {

using detail::Interface;

detail::DeclaredUniform declared(const std::string& name, GLenum type, int size = 1) {
  detail::DeclaredUniform u;
  u.name = name;
  u.type = detail::glsl_type(type);
  u.size = size;
  u.array = size > 1;
  return u;
}

/// The default scene (camera at (0, 0, 3), a point light at (2, 2, 2)) with a second light,
/// parallel, given in view space from +z, and a material and light with distinct colours.
struct PresetFixture : ::testing::Test {
  Scene scene = default_scene();
  detail::Frame frame;
  detail::DrawInputs draw;
  void SetUp() override {
    scene.lights[0].ambient = {0.5, 0.25, 1.0};
    scene.lights[0].diffuse = {0.5, 1.0, 0.25};
    scene.lights[0].specular = {0.25, 0.5, 0.5};
    scene.lights[0].attenuation = {1.0, 0.5, 0.25};
    scene.lights.push_back(Light{});
    scene.lights[1].position = {0, 0, 1, 0};
    scene.lights[1].space = LightSpace::view;
    Material m;
    m.ambient = {0.5, 0.5, 0.25};
    m.diffuse = {0.75, 0.5, 0.25, 0.5};
    m.specular = {1.0, 0.5, 0.25};
    m.shininess = 12;
    scene.materials["default"] = m;
    scene.objects[0].model = compose_transform({1, 0, 0}, {0, 0, 1}, 90, {2, 2, 2});
    frame = detail::prepare_frame(scene).value();
    draw = {&scene, &frame, &frame.objects[0]};
  }
  std::vector<double> value(const std::string& name, GLenum type, int capacity = 1) {
    std::string problem;
    auto v = detail::interface_value(declared(name, type), draw, capacity, problem);
    EXPECT_TRUE(v) << name << ": " << problem;
    return v ? v->values : std::vector<double>{};
  }
};

TEST(InterfaceDetection, FromTheDeclaredNames) {
  const auto detect = [](std::vector<detail::DeclaredUniform> u,
                         std::vector<Interface> attributes = {}) {
    return detail::detect_interfaces(u, attributes);
  };
  EXPECT_EQ(detect({declared("ModelView", GL_FLOAT_MAT4), declared("Shininess", GL_FLOAT)}),
            std::vector<Interface>{Interface::angel});
  EXPECT_EQ(detect({declared("modelViewMatrix", GL_FLOAT_MAT4)}),
            std::vector<Interface>{Interface::angel});
  EXPECT_EQ(detect({declared("model", GL_FLOAT_MAT4), declared("light.position", GL_FLOAT_VEC3)}),
            std::vector<Interface>{Interface::learnopengl});
  EXPECT_EQ(detect({declared("pointLights[3].constant", GL_FLOAT)}),
            std::vector<Interface>{Interface::learnopengl});
  // uView and uProjection are the lecture's with another lecture name, else the modern set's.
  EXPECT_EQ(detect({declared("uView", GL_FLOAT_MAT4), declared("urotate", GL_FLOAT_MAT4)}),
            std::vector<Interface>{Interface::lecture});
  EXPECT_EQ(detect({declared("uView", GL_FLOAT_MAT4)}), std::vector<Interface>{Interface::modern});
  EXPECT_EQ(detect({declared("uView", GL_FLOAT_MAT4), declared("urotate", GL_FLOAT_MAT4),
                    declared("uModel", GL_FLOAT_MAT4)}),
            (std::vector<Interface>{Interface::lecture, Interface::modern}));
  // A sampler named like a preset's colour is not the preset's.
  EXPECT_EQ(detect({declared("material.diffuse", GL_SAMPLER_2D)}), std::vector<Interface>{});
  // The preset attribute names fed count; unknown names count for nothing.
  EXPECT_EQ(detect({declared("uTint", GL_FLOAT_VEC3)}, {Interface::angel}),
            std::vector<Interface>{Interface::angel});
  EXPECT_EQ(detect({declared("uTint", GL_FLOAT_VEC3)}), std::vector<Interface>{});
}

TEST(InterfaceDetection, ReportedNames) {
  std::vector<std::string> names;
  detail::add_interface_names(names, std::vector<Interface>{Interface::learnopengl});
  detail::add_interface_names(names, std::vector<Interface>{});
  detail::add_interface_names(names, std::vector<Interface>{Interface::lecture});
  EXPECT_EQ(names, (std::vector<std::string>{"lecture", "learnopengl", "none"}));
  std::vector<std::string> one;
  detail::add_interface_names(one, std::vector<Interface>{Interface::angel});
  detail::add_interface_names(one, std::vector<Interface>{Interface::angel});
  EXPECT_EQ(one, std::vector<std::string>{"angel"});
}

TEST(InterfaceDetection, AttributeNamesPerSemantic) {
  const auto names = [](VertexSemantic s) {
    std::vector<std::string> out;
    for (const detail::AttributeName& a : detail::attribute_names(s)) out.emplace_back(a.name);
    return out;
  };
  EXPECT_EQ(names(VertexSemantic::position),
            (std::vector<std::string>{"aPosition", "vPosition", "aPos"}));
  EXPECT_EQ(names(VertexSemantic::normal), (std::vector<std::string>{"aNormal", "vNormal"}));
  EXPECT_EQ(names(VertexSemantic::color), (std::vector<std::string>{"aColor", "vColor"}));
  EXPECT_EQ(names(VertexSemantic::texcoord),
            (std::vector<std::string>{"aTexCoord", "vTexCoord", "aTexCoords"}));
}

TEST_F(PresetFixture, AngelProductsAreLightTimesMaterialOfLightZero) {
  EXPECT_EQ(value("AmbientProduct", GL_FLOAT_VEC4), (std::vector<double>{0.25, 0.125, 0.25, 1}));
  EXPECT_EQ(value("DiffuseProduct", GL_FLOAT_VEC4),
            (std::vector<double>{0.375, 0.5, 0.0625, 0.5}));  // alpha: kd.a
  EXPECT_EQ(value("SpecularProduct", GL_FLOAT_VEC4), (std::vector<double>{0.25, 0.25, 0.125, 1}));
  EXPECT_EQ(value("uSpecularProduct", GL_FLOAT_VEC3), (std::vector<double>{0.25, 0.25, 0.125}));
  EXPECT_EQ(value("Shininess", GL_FLOAT), std::vector<double>{12});
  EXPECT_EQ(value("shininess", GL_FLOAT), std::vector<double>{12});
}

TEST_F(PresetFixture, AngelLightPositionAndMatricesAreInEyeSpace) {
  // (2, 2, 2) seen from (0, 0, 3) looking at the origin.
  EXPECT_EQ(value("LightPosition", GL_FLOAT_VEC4), (std::vector<double>{2, 2, -1, 1}));
  EXPECT_EQ(value("lightPosition", GL_FLOAT_VEC3), (std::vector<double>{2, 2, -1}));
  const std::vector<double> mv = value("ModelView", GL_FLOAT_MAT4);
  const glm::dmat4 expected = frame.view * scene.objects[0].model;
  ASSERT_EQ(mv.size(), 16u);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_DOUBLE_EQ(mv[static_cast<std::size_t>(c * 4 + r)], expected[c][r]);
  EXPECT_DOUBLE_EQ(value("Model", GL_FLOAT_MAT4)[12], 1.0);        // the translation (1, 0, 0)
  EXPECT_DOUBLE_EQ(value("View", GL_FLOAT_MAT4)[14], -3.0);        // the camera at z = 3
  EXPECT_DOUBLE_EQ(value("Projection", GL_FLOAT_MAT4)[11], -1.0);  // perspective
  // NormalMatrix: the inverse transpose of V M: a rotation by 90 degrees over a scale of 2.
  const std::vector<double> n = value("NormalMatrix", GL_FLOAT_MAT3);
  ASSERT_EQ(n.size(), 9u);
  EXPECT_NEAR(n[1], 0.5, 1e-15);  // x -> y / 2
  EXPECT_NEAR(n[3], -0.5, 1e-15);
  EXPECT_NEAR(n[8], 0.5, 1e-15);
  EXPECT_EQ(detail::light_capacity({declared("LightPosition", GL_FLOAT_VEC4)}), 1);
}

TEST_F(PresetFixture, LearnOpenGLIsInWorldSpace) {
  EXPECT_EQ(value("viewPos", GL_FLOAT_VEC3), (std::vector<double>{0, 0, 3}));
  EXPECT_EQ(value("lightPos", GL_FLOAT_VEC3), (std::vector<double>{2, 2, 2}));
  EXPECT_EQ(value("light.position", GL_FLOAT_VEC3), (std::vector<double>{2, 2, 2}));
  EXPECT_EQ(value("lightColor", GL_FLOAT_VEC3), (std::vector<double>{0.5, 1.0, 0.25}));
  EXPECT_EQ(value("objectColor", GL_FLOAT_VEC3), (std::vector<double>{0.75, 0.5, 0.25}));
  EXPECT_EQ(value("material.ambient", GL_FLOAT_VEC3), (std::vector<double>{0.5, 0.5, 0.25}));
  EXPECT_EQ(value("material.shininess", GL_FLOAT), std::vector<double>{12});
  EXPECT_EQ(value("light.ambient", GL_FLOAT_VEC3), (std::vector<double>{0.5, 0.25, 1.0}));
  EXPECT_EQ(value("light.constant", GL_FLOAT), std::vector<double>{1.0});
  EXPECT_EQ(value("light.linear", GL_FLOAT), std::vector<double>{0.5});
  EXPECT_EQ(value("light.quadratic", GL_FLOAT), std::vector<double>{0.25});
  EXPECT_EQ(value("light.cutOff", GL_FLOAT), std::vector<double>{-1});  // not a spot
  EXPECT_EQ(value("light.direction", GL_FLOAT_VEC3), (std::vector<double>{0, 0, 0}));
  EXPECT_DOUBLE_EQ(value("model", GL_FLOAT_MAT4)[12], 1.0);
}

TEST_F(PresetFixture, LearnOpenGLLightsByType) {
  // dirLight: the first parallel light (light 1, from +z in view space: +z in the world too),
  // shining along -z.
  EXPECT_EQ(value("dirLight.direction", GL_FLOAT_VEC3), (std::vector<double>{0, 0, -1}));
  EXPECT_EQ(value("dirLight.diffuse", GL_FLOAT_VEC3), (std::vector<double>{1, 1, 1}));
  // pointLights[0]: light 0; pointLights[1]: none, so it adds nothing and divides by nothing.
  EXPECT_EQ(value("pointLights[0].position", GL_FLOAT_VEC3), (std::vector<double>{2, 2, 2}));
  EXPECT_EQ(value("pointLights[0].linear", GL_FLOAT), std::vector<double>{0.5});
  EXPECT_EQ(value("pointLights[1].diffuse", GL_FLOAT_VEC3), (std::vector<double>{0, 0, 0}));
  EXPECT_EQ(value("pointLights[1].constant", GL_FLOAT), std::vector<double>{1});
  // spotLight: none in the scene.
  EXPECT_EQ(value("spotLight.cutOff", GL_FLOAT), std::vector<double>{-1});
  EXPECT_EQ(value("spotLight.direction", GL_FLOAT_VEC3), (std::vector<double>{0, 0, -1}));
  EXPECT_EQ(value("spotLight.specular", GL_FLOAT_VEC3), (std::vector<double>{0, 0, 0}));
  // A spot light: its cosine and its world-space axis.
  scene.lights[0].spot = Spot{{0, -1, 0}, 60.0, 0.0};
  frame = detail::prepare_frame(scene).value();
  draw = {&scene, &frame, &frame.objects[0]};
  const std::vector<double> cut = value("spotLight.cutOff", GL_FLOAT);
  ASSERT_EQ(cut.size(), 1u);
  EXPECT_NEAR(cut[0], 0.5, 1e-15);
  const std::vector<double> axis = value("spotLight.direction", GL_FLOAT_VEC3);
  ASSERT_EQ(axis.size(), 3u);
  EXPECT_NEAR(axis[1], -1.0, 1e-15);
  EXPECT_EQ(value("pointLights[0].diffuse", GL_FLOAT_VEC3), (std::vector<double>{0, 0, 0}));
}

TEST_F(PresetFixture, LightsLeftOut) {
  const detail::TypedLightRoom room =
      detail::typed_light_room({declared("dirLight.direction", GL_FLOAT_VEC3),
                                declared("pointLights[0].position", GL_FLOAT_VEC3)});
  EXPECT_TRUE(room.parallel);
  EXPECT_EQ(room.points, 1);
  EXPECT_FALSE(room.spot);
  EXPECT_EQ(detail::lights_left_out(0, room, frame), "");
  scene.lights.push_back(Light{});  // a second point light: no room for it
  frame = detail::prepare_frame(scene).value();
  EXPECT_EQ(detail::lights_left_out(0, room, frame),
            "the program takes one parallel light (dirLight) and 1 point light (pointLights); "
            "the scene's light 2 (counted from 0 in the request's order) is left out");
  EXPECT_EQ(detail::lights_left_out(1, {}, frame),
            "the program takes 1 light but the scene has 3; the rest are left out");
  EXPECT_EQ(detail::lights_left_out(4, {}, frame), "");
}

TEST_F(PresetFixture, MismatchesAndUnboundNames) {
  std::string problem;
  EXPECT_FALSE(
      detail::interface_value(declared("AmbientProduct", GL_FLOAT_MAT4), draw, 1, problem));
  EXPECT_EQ(problem,
            "uniform \"AmbientProduct\" is declared mat4, but the interface binds it as vec4 or "
            "vec3; it is left unset");
  EXPECT_FALSE(detail::interface_value(declared("Shininess", GL_FLOAT, 2), draw, 1, problem));
  EXPECT_NE(problem.find("declared float[2]"), std::string::npos);
  EXPECT_FALSE(detail::interface_value(declared("light.outerCutOff", GL_FLOAT), draw, 1, problem));
  EXPECT_TRUE(problem.empty());
  EXPECT_NE(detail::preset_unbound_reason("spotLight.outerCutOff"), "");
  EXPECT_EQ(detail::preset_unbound_reason("light.cutOff"), "");
}

TEST_F(PresetFixture, EveryListedNameHasAValue) {
  const GLenum types[] = {GL_FLOAT_MAT4, GL_FLOAT_VEC4, GL_FLOAT_VEC3,
                          GL_FLOAT_VEC2, GL_FLOAT,      GL_INT};
  for (const std::string& pattern : detail::interface_uniform_names()) {
    const std::string name = detail::with_indices(pattern, "");
    bool bound = false;
    for (GLenum t : types) {
      std::string problem;
      bound = bound || detail::interface_value(declared(name, t), draw, 4, problem).has_value();
    }
    EXPECT_TRUE(bound) << name;
    EXPECT_TRUE(detail::uniform_interface(name).has_value()) << name;
  }
}

}  // namespace
}  // namespace shadepipe
