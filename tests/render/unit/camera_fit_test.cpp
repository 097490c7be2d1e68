// fit_camera and Camera::fit: exact framings of each kind of mesh (the support of a sphere,
// box, square, torus and inline vertices under their model matrices) against the distances
// computed by hand, the kept view direction, orthographic framing, and the frame both
// renderers prepare (prepare_frame) seeing from the fitted camera, with pixels of the
// float64 reference renderer.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <shadepipe/reference.hpp>
#include <shadepipe/scene.hpp>

#include "scene/frame.hpp"

namespace shadepipe {
namespace {

/// tan of the half angle the fitted bounds may fill: tan(fov / 2) / 1.1.
double fitted_tan(double fov_deg = 45.0) {
  return std::tan(fov_deg * std::numbers::pi / 360.0) / 1.1;
}

Scene one(MeshSource mesh, const glm::dmat4& model = glm::dmat4(1.0)) {
  Scene s;
  s.width = s.height = 64;
  Object o;
  o.name = "o";
  o.mesh = std::move(mesh);
  o.model = model;
  s.objects.push_back(o);
  s.lights.push_back(Light{});
  return s;
}

Camera fit_ok(const Scene& s) {
  auto c = fit_camera(s);
  if (!c) {
    ADD_FAILURE() << c.error().message;
    return {};
  }
  return c.value();
}

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tolerance = 1e-12) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

TEST(CameraFit, UnitSphereTouchesTheMarginFromTheDefaultDirection) {
  const Camera c = fit_ok(one(SphereMesh{}));
  // The sphere's silhouette cone has half angle asin(1 / D); it fits when that is the
  // fitted half angle: D = 1 / sin(atan t) = sqrt(1 + t^2) / t.
  const double t = fitted_tan();
  const double d = std::sqrt(1 + t * t) / t;
  expect_near(c.target, glm::dvec3(0.0));
  expect_near(c.eye, glm::dvec3(0, 0, d));
  EXPECT_EQ(c.up, glm::dvec3(0, 1, 0));
  EXPECT_EQ(c.fov_y_deg, 45.0);
  EXPECT_NEAR(c.near, (d - 1) / 2, 1e-12);  // half the depth of the nearest point
  EXPECT_NEAR(c.far, 1.5 * (d + 1), 1e-12);
  EXPECT_FALSE(c.fit);
}

TEST(CameraFit, BoxesSquaresAndToriAreFramedByTheirOwnShape) {
  const double t = fitted_tan();
  const double h = std::atan(t);
  // A cube of edge 2 at (10, 0, 0): its corner (11, 1, 1) touches the side planes:
  // D = 1 + 1 / t.
  const Camera cube =
      fit_ok(one(CubeMesh{2.0}, compose_transform({10, 0, 0}, {0, 1, 0}, 0, {1, 1, 1})));
  expect_near(cube.target, glm::dvec3(10, 0, 0));
  expect_near(cube.eye, glm::dvec3(10, 0, 1 + 1 / t));
  // A square of side 4 in the xz plane seen from +z: its near corner (2, 0, 2) touches the
  // right plane: D = (2 cos h + 2 sin h) / sin h; near is half the depth of that corner.
  const Camera plane = fit_ok(one(PlaneMesh{4.0, 1}));
  EXPECT_NEAR(plane.eye.z, (2 * std::cos(h) + 2 * std::sin(h)) / std::sin(h), 1e-12);
  EXPECT_NEAR(plane.near, (plane.eye.z - 2) / 2, 1e-12);
  // A torus in the xy plane: support R |(n_x, n_y)| + r |n| along the right plane's normal
  // (cos h, 0, sin h): D = (cos h + r) / sin h.
  const Camera torus = fit_ok(one(TorusMesh{1.0, 0.25, 48, 24}));
  EXPECT_NEAR(torus.eye.z, (std::cos(h) + 0.25) / std::sin(h), 1e-12);
}

TEST(CameraFit, WideImagesFitTheHeightAndTallOnesTheWidth) {
  const double t = fitted_tan();
  // An ellipsoid twice as wide as high (sphere scaled by (2, 1, 1)).
  const glm::dmat4 wide = compose_transform({0, 0, 0}, {0, 1, 0}, 0, {2, 1, 1});
  Scene s = one(SphereMesh{}, wide);
  // Square: the width decides. Right plane normal (cos hx, 0, sin hx); support
  // |L^T n| = sqrt(4 cos^2 + sin^2).
  const double hx = std::atan(t);
  const double square =
      std::sqrt(4 * std::cos(hx) * std::cos(hx) + std::sin(hx) * std::sin(hx)) / std::sin(hx);
  EXPECT_NEAR(fit_ok(s).eye.z, square, 1e-12);
  // Three times as wide as high: tan hx = 3 t, and the height (support 1) decides.
  s.width = 192;
  const double wide_hx = std::atan(3 * t);
  const double by_width =
      std::sqrt(4 * std::cos(wide_hx) * std::cos(wide_hx) + std::sin(wide_hx) * std::sin(wide_hx)) /
      std::sin(wide_hx);
  const double by_height = 1 / std::sin(std::atan(t));
  ASSERT_GT(by_height, by_width);
  EXPECT_NEAR(fit_ok(s).eye.z, by_height, 1e-12);
}

TEST(CameraFit, TheViewDirectionAndUpAreKept) {
  Scene s = one(SphereMesh{0.5}, compose_transform({1, 2, 3}, {0, 1, 0}, 0, {1, 1, 1}));
  s.camera.eye = {5, 5, 5};
  s.camera.target = {4, 4, 4};
  s.camera.up = {0, 0, 1};
  const Camera c = fit_ok(s);
  expect_near(c.target, glm::dvec3(1, 2, 3));
  const glm::dvec3 dir = glm::normalize(c.eye - c.target);
  expect_near(dir, glm::normalize(glm::dvec3(1, 1, 1)));
  EXPECT_EQ(c.up, glm::dvec3(0, 0, 1));
  // Any direction frames a sphere alike: radius 0.5 at the fitted half angle.
  const double t = fitted_tan();
  EXPECT_NEAR(glm::length(c.eye - c.target), 0.5 * std::sqrt(1 + t * t) / t, 1e-12);
}

TEST(CameraFit, InlineMeshesAreFramedByTheirVertices) {
  InlineMesh segment;
  segment.topology = Topology::lines;
  segment.positions = {0, 0, 0, 4, 0, 0};
  const Scene s = one(segment, compose_transform({-1, 1, 0}, {0, 1, 0}, 0, {1, 1, 1}));
  const Camera c = fit_ok(s);
  const double t = fitted_tan();
  const double h = std::atan(t);
  expect_near(c.target, glm::dvec3(1, 1, 0));
  // The end at x = 3 (2 from the centre) against the right plane: D = 2 cos h / sin h.
  EXPECT_NEAR(c.eye.z, 2 * std::cos(h) / std::sin(h), 1e-12);
  EXPECT_NEAR(c.near, c.eye.z / 2, 1e-12);  // the segment lies at depth D
  EXPECT_NEAR(c.far, 1.5 * c.eye.z, 1e-12);
}

TEST(CameraFit, OrthographicSetsTheHeight) {
  Scene s = one(SphereMesh{});
  s.camera.projection = Projection::orthographic;
  const Camera c = fit_ok(s);
  EXPECT_NEAR(c.ortho_height, 2 * 1.1, 1e-12);
  // The eye one box radius (sqrt 3) before the nearest point (z = 1).
  const double r = std::sqrt(3.0);
  expect_near(c.eye, glm::dvec3(0, 0, 1 + r));
  EXPECT_NEAR(c.near, r / 2, 1e-12);
  EXPECT_NEAR(c.far, (1 + r) + 1 + r / 2, 1e-12);
  // A wide image: the height is what the width needs.
  s.objects[0].model = compose_transform({0, 0, 0}, {0, 1, 0}, 0, {4, 1, 1});
  s.width = 128;  // aspect 2: half-width 4 needs half-height 2
  EXPECT_NEAR(fit_ok(s).ortho_height, 2 * 1.1 * 2, 1e-12);
}

TEST(CameraFit, NothingDrawnKeepsTheCamera) {
  Scene s = one(SphereMesh{});
  s.objects.clear();
  s.camera.fit = true;
  const Camera c = fit_ok(s);
  EXPECT_EQ(c.eye, s.camera.eye);
  EXPECT_EQ(c.near, s.camera.near);
  EXPECT_FALSE(c.fit);
  s.objects.push_back(Object{"empty", InlineMesh{}, "default", glm::dmat4(1.0), {}, {}, {}});
  EXPECT_EQ(fit_ok(s).eye, s.camera.eye);
  s.camera.target = s.camera.eye;
  EXPECT_FALSE(fit_camera(s).ok());
}

TEST(CameraFit, BothRenderersSeeFromTheFittedCamera) {
  Scene s = default_scene();
  s.width = s.height = 128;
  s.camera.eye = {0, 0, 40};  // far away: the sphere would be a few pixels wide
  s.camera.fit = true;
  auto frame = detail::prepare_frame(s);
  ASSERT_TRUE(frame.ok()) << frame.error().message;
  const Camera fitted = fit_ok(s);
  EXPECT_EQ(frame->camera.eye, fitted.eye);
  EXPECT_EQ(frame->view, view_matrix(fitted).value());
  EXPECT_EQ(frame->projection, projection_matrix(fitted, 1.0));

  // The silhouette's radius is 1 / 1.1 of the half-height: 64 / 1.1 = 58.2 pixels, so rows
  // 0 to 4 (centres 0.5 .. 4.5 from the top) are empty and row 7 on the axis is covered.
  ReferenceOptions one_sample;
  one_sample.supersample = 1;
  auto image = render_reference(s, one_sample);
  ASSERT_TRUE(image.ok()) << image.error().message;
  const auto lit = [&](int x, int y) { return image->pixel(x, y)[0] > 0.0; };
  EXPECT_FALSE(lit(64, 4));
  EXPECT_TRUE(lit(64, 7));
  EXPECT_FALSE(lit(4, 64));
  EXPECT_TRUE(lit(7, 64));
  EXPECT_FALSE(lit(64, 123));
  EXPECT_TRUE(lit(64, 120));
  s.camera.fit = false;
  auto far_image = render_reference(s, one_sample);
  ASSERT_TRUE(far_image.ok());
  EXPECT_FALSE(far_image->pixel(64, 50)[0] > 0.0);  // unfitted: a small disc
}

}  // namespace
}  // namespace shadepipe
