// Unit tier: the GLSL constants of inlined lighting (render/src/renderer/inline_lighting.cpp): each
// value written as the shortest decimal that reads back as the float a uniform would hold,
// always a GLSL float literal, and no constants at all for values a literal cannot carry.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "renderer/inline_lighting.hpp"

namespace shadepipe::detail {
namespace {

std::string constants(const Material& m, const glm::dvec3& ambient,
                      const std::vector<EyeLight>& lights) {
  auto c = lighting_constants(m, ambient, lights);
  EXPECT_TRUE(c.has_value());
  return c.value_or("");
}

TEST(InlineLightingConstants, MaterialAndLightsInStructOrder) {
  Material m;
  m.ambient = {0.2, 0.1, 0.0};
  m.diffuse = {0.8, 0.3, 0.3, 1.0};
  m.specular = {1.0, 1.0, 1.0};
  m.shininess = 32.0;
  m.emission = {-0.0, 0.0, 0.5};
  EyeLight point;
  point.position = {2.0, 2.0, -1.0};
  point.ambient = {0.0, 0.0, 0.0};
  point.diffuse = point.specular = {0.5, 0.5, 0.5};
  point.attenuation = {1.0, 0.1, 0.01};
  EyeLight spot = point;
  spot.kind = LightKind::spot;
  spot.direction = {0.0, -1.0, 0.0};
  spot.cos_cutoff = 0.9396926207859084;
  spot.exponent = 8.0;
  EyeLight parallel;
  parallel.kind = LightKind::parallel;
  parallel.direction = {0.0, 0.0, 1.0};
  parallel.ambient = parallel.diffuse = parallel.specular = {0.3, 0.3, 0.3};
  EXPECT_EQ(constants(m, {0.2, 0.2, 0.2}, {spot, point, parallel}),
            "const SpMaterial uMaterial = SpMaterial(vec3(0.2, 0.1, 0.0), vec4(0.8, 0.3, 0.3, "
            "1.0), vec3(1.0, 1.0, 1.0), 32.0, vec3(-0.0, 0.0, 0.5)); const vec3 uGlobalAmbient "
            "= vec3(0.2, 0.2, 0.2); const SpPointLight uPoint[1] = SpPointLight[1]("
            "SpPointLight(vec3(2.0, 2.0, -1.0), vec3(0.0, 0.0, 0.0), vec3(0.5, 0.5, 0.5), "
            "vec3(0.5, 0.5, 0.5), vec3(1.0, 0.1, 0.01))); const SpParallelLight uParallel[1] "
            "= SpParallelLight[1](SpParallelLight(vec3(0.0, 0.0, 1.0), vec3(0.3, 0.3, 0.3), "
            "vec3(0.3, 0.3, 0.3), vec3(0.3, 0.3, 0.3))); const SpSpotLight uSpot[1] = "
            "SpSpotLight[1](SpSpotLight(vec3(2.0, 2.0, -1.0), vec3(0.0, -1.0, 0.0), "
            "0.9396926, 8.0, vec3(0.0, 0.0, 0.0), vec3(0.5, 0.5, 0.5), vec3(0.5, 0.5, 0.5), "
            "vec3(1.0, 0.1, 0.01)));");
}

TEST(InlineLightingConstants, EveryLiteralReadsBackAsTheUniformsFloat) {
  // Values whose shortest float spelling needs all nine digits or an exponent.
  const double values[] = {0.1, 1.0 / 3.0, 123456789.0, 3.0e-12, 7.7e11, 0.9999999403953552};
  for (double v : values) {
    Material m;
    m.shininess = v;
    const std::string text = constants(m, {0.0, 0.0, 0.0}, {});
    const std::string head = "vec3(1.0, 1.0, 1.0), ";  // the default specular, then shininess
    const auto at = text.find(head);
    ASSERT_NE(at, std::string::npos) << text;
    const char* literal = text.c_str() + at + head.size();
    char* end = nullptr;
    const float parsed = std::strtof(literal, &end);
    EXPECT_EQ(parsed, static_cast<float>(v)) << "shininess " << v << " written as " << literal;
    EXPECT_TRUE(std::string(literal, static_cast<std::size_t>(end - literal)).find_first_of(".e") !=
                std::string::npos)
        << "not a GLSL float literal: "
        << std::string(literal, static_cast<std::size_t>(end - literal));
  }
}

TEST(InlineLightingConstants, NoConstantsForValuesALiteralCannotCarry) {
  const double bad[] = {1e39, -1e39, 1e-40, 1e13, -2e12, 5e-13};
  for (double v : bad) {
    Material m;
    m.emission = {0.0, v, 0.0};
    EXPECT_FALSE(lighting_constants(m, {0.0, 0.0, 0.0}, {}).has_value()) << v;
    EyeLight l;
    l.position = {v, 0.0, 0.0};
    EXPECT_FALSE(lighting_constants(Material{}, {0.0, 0.0, 0.0}, {l}).has_value()) << v;
  }
  // Zero of either sign, and the ends of the range, are fine.
  Material m;
  m.emission = {-0.0, 1e12, 1e-12};
  EXPECT_TRUE(lighting_constants(m, {0.0, 0.0, 0.0}, {}).has_value());
}

}  // namespace
}  // namespace shadepipe::detail
