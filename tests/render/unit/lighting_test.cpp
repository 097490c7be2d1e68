// The modified Phong model of docs/MODEL.md#the-reflection-model, checked against values worked out
// by hand for configurations chosen so that the angles are known exactly, and each extreme rule of
// api/NUMERICS.md on its own.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "reference/lighting.hpp"

namespace shadepipe::detail {
namespace {

constexpr double kTol = 1e-12;
const double kSqrt3 = std::sqrt(3.0);

Material black_material() {
  Material m;
  m.ambient = glm::dvec3(0.0);
  m.diffuse = glm::dvec4(0.0, 0.0, 0.0, 1.0);
  m.specular = glm::dvec3(0.0);
  m.emission = glm::dvec3(0.0);
  m.shininess = 1.0;
  return m;
}

EyeLight point_light(const glm::dvec3& position) {
  EyeLight l;
  l.kind = LightKind::point;
  l.position = position;
  l.ambient = glm::dvec3(0.0);
  l.diffuse = glm::dvec3(1.0);
  l.specular = glm::dvec3(1.0);
  return l;
}

EyeLight parallel_light(const glm::dvec3& towards_light) {
  EyeLight l = point_light(glm::dvec3(0.0));
  l.kind = LightKind::parallel;
  l.direction = glm::normalize(towards_light);
  return l;
}

glm::dvec3 eval(const glm::dvec3& p, const glm::dvec3& n, const Material& m,
                const std::vector<EyeLight>& lights, Reflection r = Reflection::blinn_phong,
                const glm::dvec3& g = glm::dvec3(0.0)) {
  return lighting_intensity(p, n, m, lights, g, r);
}

void expect_near(const glm::dvec3& actual, const glm::dvec3& expected, double tol = kTol) {
  EXPECT_NEAR(actual.x, expected.x, tol);
  EXPECT_NEAR(actual.y, expected.y, tol);
  EXPECT_NEAR(actual.z, expected.z, tol);
}

const glm::dvec3 kPoint(0.0, 0.0, -2.0);  // on the view axis: V = (0, 0, 1)
const glm::dvec3 kFacing(0.0, 0.0, 1.0);  // N = V

TEST(Powz, ZeroToTheZeroIsOne) {
  EXPECT_EQ(powz(0.0, 0.0), 1.0);
  EXPECT_EQ(powz(-1.0, 0.0), 1.0);
  EXPECT_EQ(powz(0.0, 2.0), 0.0);
  EXPECT_EQ(powz(-0.5, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(powz(0.5, 2.0), 0.25);
  // A cosine rounded just above 1 stays bounded under a huge exponent.
  EXPECT_EQ(powz(1.0 + 1e-15, 1e300), 1.0);
}

TEST(Lighting, DiffuseAtSixtyDegrees) {
  Material m = black_material();
  m.diffuse = glm::dvec4(0.5, 0.25, 1.0, 1.0);
  // The light 2 units from p, 60 degrees off the normal: N.L = cos 60 = 1/2.
  EyeLight l = point_light(kPoint + 2.0 * glm::dvec3(kSqrt3 / 2.0, 0.0, 0.5));
  l.diffuse = glm::dvec3(1.0, 0.8, 0.6);
  expect_near(eval(kPoint, kFacing, m, {l}), glm::dvec3(0.25, 0.1, 0.3));
}

TEST(Lighting, BlinnPhongSpecularAtKnownAngle) {
  Material m = black_material();
  m.specular = glm::dvec3(0.5);
  m.shininess = 10.0;
  // L 60 degrees off N = V: H is halfway, 30 degrees off N.
  const EyeLight l = parallel_light({kSqrt3 / 2.0, 0.0, 0.5});
  const double expected = 0.5 * std::pow(std::cos(std::numbers::pi / 6.0), 10.0);
  expect_near(eval(kPoint, kFacing, m, {l}), glm::dvec3(expected));
}

TEST(Lighting, PhongSpecularAtKnownAngle) {
  Material m = black_material();
  m.specular = glm::dvec3(0.5);
  m.shininess = 10.0;
  // R = reflect(-L, N) is 60 degrees off N on the other side: R.V = cos 60 = 1/2.
  const EyeLight l = parallel_light({kSqrt3 / 2.0, 0.0, 0.5});
  expect_near(eval(kPoint, kFacing, m, {l}, Reflection::phong),
              glm::dvec3(0.5 * std::pow(0.5, 10.0)));
}

TEST(Lighting, AttenuationAtDistanceTwo) {
  Material m = black_material();
  m.diffuse = glm::dvec4(0.8, 0.4, 0.2, 1.0);
  EyeLight l = point_light(kPoint + glm::dvec3(0.0, 0.0, 2.0));  // along N, d = 2
  l.attenuation = glm::dvec3(1.0, 0.1, 0.01);
  const double att = 1.0 / (1.0 + 0.1 * 2.0 + 0.01 * 4.0);
  expect_near(eval(kPoint, kFacing, m, {l}), glm::dvec3(0.8, 0.4, 0.2) * att);
}

TEST(Lighting, SpotInsideAndOutsideTheCone) {
  Material m = black_material();
  m.diffuse = glm::dvec4(1.0, 1.0, 1.0, 1.0);
  m.ambient = glm::dvec3(0.5);
  EyeLight l = point_light(kPoint + glm::dvec3(0.0, 0.0, 2.0));  // along N: N.L = 1
  l.kind = LightKind::spot;
  l.ambient = glm::dvec3(0.2);
  l.cos_cutoff = std::cos(20.0 * std::numbers::pi / 180.0);
  l.exponent = 8.0;
  const double ten = 10.0 * std::numbers::pi / 180.0, thirty = 3.0 * ten;

  // Axis 10 degrees off -L: inside the 20 degree cone, spot = cos(10 deg)^8.
  l.direction = glm::dvec3(std::sin(ten), 0.0, -std::cos(ten));
  expect_near(eval(kPoint, kFacing, m, {l}), glm::dvec3(0.1 + std::pow(std::cos(ten), 8.0)));

  // Axis 30 degrees off: outside, only the (never spotted) ambient term is left.
  l.direction = glm::dvec3(std::sin(thirty), 0.0, -std::cos(thirty));
  expect_near(eval(kPoint, kFacing, m, {l}), glm::dvec3(0.1));
}

TEST(Lighting, ShininessZeroGivesConstantSpecular) {
  Material m = black_material();
  m.specular = glm::dvec3(0.25);
  m.shininess = 0.0;
  // p 60 degrees off the view axis so that V = L: R.V = cos 120 < 0, yet 0^0 = 1.
  const glm::dvec3 dir(kSqrt3 / 2.0, 0.0, 0.5);
  const glm::dvec3 p = -2.0 * dir;
  const EyeLight l = parallel_light(dir);
  expect_near(eval(p, kFacing, m, {l}, Reflection::phong), glm::dvec3(0.25));
  expect_near(eval(p, kFacing, m, {l}, Reflection::blinn_phong), glm::dvec3(0.25));
  // Where N.L <= 0 there is still no specular at all.
  expect_near(eval(p, -kFacing, m, {l}, Reflection::phong), glm::dvec3(0.0));
}

TEST(Lighting, LightOnTheSurfaceUsesLEqualsN) {
  Material m = black_material();
  m.diffuse = glm::dvec4(0.5, 0.5, 0.5, 1.0);
  m.specular = glm::dvec3(0.25);
  m.shininess = 4.0;
  const double thirty = std::numbers::pi / 6.0;
  const glm::dvec3 n(std::sin(thirty), 0.0, std::cos(thirty));
  EyeLight l = point_light(kPoint);
  l.attenuation = glm::dvec3(2.0, 0.5, 0.25);  // d = 0: att = 1 / c0
  // L = N, N.L = 1; H halfway between N and V is 15 degrees off N.
  const double expected = (0.5 + 0.25 * std::pow(std::cos(thirty / 2.0), 4.0)) / 2.0;
  expect_near(eval(kPoint, n, m, {l}), glm::dvec3(expected));
  // "On the surface" is relative to |p|: 1e-9 away from a point 2 from the eye is on it.
  l.position = kPoint + glm::dvec3(1e-9, 0.0, 0.0);
  expect_near(eval(kPoint, n, m, {l}), glm::dvec3(expected));
  // A surface point at the eye with the light there too: V = (0, 0, 1), L = N.
  l.position = glm::dvec3(0.0);
  const glm::dvec3 at_eye = eval(glm::dvec3(0.0), n, m, {l});
  EXPECT_TRUE(std::isfinite(at_eye.x));
  expect_near(at_eye, glm::dvec3(expected));
}

TEST(Lighting, LightOppositeTheViewerHasNoBlinnSpecular) {
  Material m = black_material();
  m.diffuse = glm::dvec4(0.5, 0.5, 0.5, 1.0);
  m.specular = glm::dvec3(1.0);
  m.shininess = 0.0;  // would give a full specular wherever H is defined
  // L = -V: the light is straight behind the point, the normal faces it.
  const EyeLight l = parallel_light({0.0, 0.0, -1.0});
  expect_near(eval(kPoint, -kFacing, m, {l}, Reflection::blinn_phong), glm::dvec3(0.5));
  m.shininess = 8.0;
  expect_near(eval(kPoint, -kFacing, m, {l}, Reflection::phong), glm::dvec3(0.5));
}

TEST(Lighting, ZeroNormalFacesTheViewer) {
  Material m = black_material();
  m.diffuse = glm::dvec4(1.0, 0.5, 0.25, 1.0);
  const EyeLight at_eye = point_light(glm::dvec3(0.0));  // L = V, d = 2
  const glm::dvec3 full(1.0, 0.5, 0.25);
  expect_near(eval(kPoint, glm::dvec3(0.0), m, {at_eye}), full);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expect_near(eval(kPoint, glm::dvec3(nan, 0.0, 0.0), m, {at_eye}), full);
  // A normal of length 1e-21 is degenerate: N = V, so light from +x gives N.L = 0, whereas
  // normalising it would have given N = +x and a full diffuse term.
  const EyeLight from_x = parallel_light({1.0, 0.0, 0.0});
  expect_near(eval(kPoint, glm::dvec3(1e-21, 0.0, 0.0), m, {from_x}), glm::dvec3(0.0));
  expect_near(eval(kPoint, glm::dvec3(1e-15, 0.0, 0.0), m, {from_x}), full);
}

TEST(Lighting, ParallelLightIgnoresAttenuation) {
  Material m = black_material();
  m.diffuse = glm::dvec4(0.6, 0.6, 0.6, 1.0);
  EyeLight l = parallel_light({kSqrt3 / 2.0, 0.0, 0.5});
  l.attenuation = glm::dvec3(5.0, 3.0, 2.0);
  expect_near(eval(kPoint, kFacing, m, {l}), glm::dvec3(0.3));
}

TEST(Lighting, AmbientIsNotAttenuatedNorSpotted) {
  Material m = black_material();
  m.ambient = glm::dvec3(0.5, 0.25, 1.0);
  m.diffuse = glm::dvec4(1.0);
  EyeLight l = point_light(kPoint + glm::dvec3(0.0, 0.0, 10.0));
  l.ambient = glm::dvec3(0.4);
  l.attenuation = glm::dvec3(1.0, 1.0, 1.0);  // att = 1/111 on diffuse
  expect_near(eval(kPoint, kFacing, m, {l}),
              glm::dvec3(0.5, 0.25, 1.0) * 0.4 + glm::dvec3(1.0 / 111.0));
  // Behind the surface: ambient alone, at full strength.
  expect_near(eval(kPoint, -kFacing, m, {l}), glm::dvec3(0.2, 0.1, 0.4));
}

TEST(Lighting, EmissionAndGlobalAmbient) {
  Material m = black_material();
  m.ambient = glm::dvec3(0.5, 0.5, 0.25);
  m.emission = glm::dvec3(0.1, 0.2, 0.3);
  m.diffuse = glm::dvec4(0.0, 0.0, 0.0, 0.4);
  const glm::dvec3 g(0.2, 0.4, 0.8);
  const glm::dvec3 i = eval(kPoint, kFacing, m, {}, Reflection::blinn_phong, g);
  expect_near(i, glm::dvec3(0.2, 0.4, 0.5));
  // Output: RGB clamped, alpha from the diffuse colour.
  m.emission = glm::dvec3(2.0, 0.0, 0.5);
  const glm::dvec4 c = shade_point(kPoint, kFacing, m, {}, g, Reflection::blinn_phong);
  EXPECT_EQ(c.x, 1.0);
  EXPECT_NEAR(c.y, 0.2, kTol);
  EXPECT_NEAR(c.z, 0.7, kTol);
  EXPECT_EQ(c.w, 0.4);
}

TEST(Lighting, InfiniteAttenuationSaturates) {
  Material m = black_material();
  m.diffuse = glm::dvec4(0.5, 0.0, 0.5, 1.0);
  m.specular = glm::dvec3(0.0, 0.0, 1e300);
  m.shininess = 1e300;
  EyeLight l = point_light(kPoint + glm::dvec3(0.0, 0.0, 1e-3));
  l.attenuation = glm::dvec3(0.0, 0.0, 1e-300);  // would be 1 / 1e-306
  l.specular = glm::dvec3(1e300);
  const glm::dvec3 i = eval(kPoint, kFacing, m, {l});
  EXPECT_DOUBLE_EQ(i.x, 0.5 * 1e30);
  EXPECT_EQ(i.y, 0.0);  // a zero colour times the saturated attenuation stays 0, not NaN
  EXPECT_FALSE(std::isnan(i.z));
  const glm::dvec4 c = lighting_colour(i, m);
  EXPECT_EQ(c, glm::dvec4(1.0, 0.0, 1.0, 1.0));
}

}  // namespace
}  // namespace shadepipe::detail
