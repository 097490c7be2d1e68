// GL tier: inline meshes of lines and points, drawn by the built-in model in every shading
// and by a custom program, light exactly the pixels their primitives cover and nothing
// else; line_width and point_size apply; loops and strips draw the lines they expand to.
#include <gtest/gtest.h>

#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "gl_fixture.hpp"

namespace shadepipe {
namespace {

constexpr int kSize = 64;

/// NDC (= world, under this camera) of a pixel centre: column x, row y from the top.
double ndc_x(int x) {
  return (x + 0.5) / (kSize / 2.0) - 1.0;
}
double ndc_y(int y) {
  return 1.0 - (y + 0.5) / (kSize / 2.0);
}

/// 64x64 orthographic view of [-1, 1]^2; one white parallel light from the camera; the
/// default material is white diffuse only.
Scene flat_view() {
  Scene s;
  s.width = s.height = kSize;
  s.camera.eye = {0.0, 0.0, 3.0};
  s.camera.projection = Projection::orthographic;
  s.camera.ortho_height = 2.0;
  Light l;
  l.position = {0.0, 0.0, 1.0, 0.0};
  l.ambient = l.specular = {0.0, 0.0, 0.0};
  s.lights.push_back(l);
  Material m;
  m.ambient = m.specular = {0.0, 0.0, 0.0};
  m.diffuse = {1.0, 1.0, 1.0, 1.0};
  s.materials["default"] = m;
  return s;
}

/// The red of a white, normal-less vertex at pixel (x, y): it faces the viewer (N = V, from
/// the eye at distance 3 through the point), lit by the light from +z: 255 * V.z.
int head_on_red(int x, int y) {
  return static_cast<int>(
      std::lround(255.0 * 3.0 / std::sqrt(ndc_x(x) * ndc_x(x) + ndc_y(y) * ndc_y(y) + 9.0)));
}

std::set<std::pair<int, int>> lit_pixels(const Image& img) {
  std::set<std::pair<int, int>> lit;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.pixel(x, y)[0] != 0 || img.pixel(x, y)[1] != 0 || img.pixel(x, y)[2] != 0)
        lit.insert({x, y});
  return lit;
}

Object mesh_object(InlineMesh m) {
  Object o;
  o.name = "prims";
  o.mesh = std::move(m);
  return o;
}

/// Three points at pixel centres (10, 10), (32, 20), (50, 40), without normals.
InlineMesh three_points() {
  InlineMesh m;
  m.topology = Topology::points;
  m.positions = {ndc_x(10), ndc_y(10), 0, ndc_x(32), ndc_y(20), 0, ndc_x(50), ndc_y(40), 0};
  return m;
}

/// A horizontal line through the centres of row 31, from column 8 to column 56.
InlineMesh row_line() {
  InlineMesh m;
  m.topology = Topology::lines;
  m.positions = {ndc_x(8), ndc_y(31), 0, ndc_x(56), ndc_y(31), 0};
  return m;
}

class TopologyTest : public ::testing::TestWithParam<Shading> {};

std::string shading_name(const ::testing::TestParamInfo<Shading>& info) {
  return info.param == Shading::phong     ? "phong"
         : info.param == Shading::gouraud ? "gouraud"
                                          : "flat";
}

TEST_P(TopologyTest, PointsLightTheirPixelsAndNothingElse) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = flat_view();
  scene.shading = GetParam();
  scene.objects.push_back(mesh_object(three_points()));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_EQ(lit_pixels(out->image), (std::set<std::pair<int, int>>{{10, 10}, {32, 20}, {50, 40}}));
  // A normal-less point faces the viewer.
  EXPECT_NEAR(out->image.pixel(32, 20)[0], head_on_red(32, 20), 1);
  EXPECT_EQ(out->stats.points, 3u);
  EXPECT_EQ(out->stats.triangles, 0u);

  // point_size 3: 3x3 squares around the same centres.
  scene.point_size = 3.0;
  out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  std::set<std::pair<int, int>> squares;
  for (auto [cx, cy] : {std::pair{10, 10}, std::pair{32, 20}, std::pair{50, 40}})
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) squares.insert({cx + dx, cy + dy});
  EXPECT_EQ(lit_pixels(out->image), squares);
}

TEST_P(TopologyTest, ALineLightsItsRowAndNothingElse) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = flat_view();
  scene.shading = GetParam();
  scene.objects.push_back(mesh_object(row_line()));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  const auto lit = lit_pixels(out->image);
  EXPECT_GE(lit.size(), 47u);
  EXPECT_LE(lit.size(), 49u);
  for (auto [x, y] : lit) {
    EXPECT_EQ(y, 31) << "pixel " << x << "," << y << " is lit off the line";
    EXPECT_GE(x, 8);
    EXPECT_LE(x, 56);
  }
  EXPECT_EQ(out->stats.lines, 1u);
  EXPECT_EQ(out->stats.triangles, 0u);
}

INSTANTIATE_TEST_SUITE_P(Shadings, TopologyTest,
                         ::testing::Values(Shading::phong, Shading::gouraud, Shading::flat),
                         shading_name);

TEST(Topology, LineWidthWidensLines) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = flat_view();
  scene.line_width = 3.0;
  scene.objects.push_back(mesh_object(row_line()));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  std::set<int> rows;
  for (auto [x, y] : lit_pixels(out->image)) rows.insert(y);
  EXPECT_EQ(rows, (std::set<int>{30, 31, 32}));
}

TEST(Topology, AStripAndALoopDrawTheLinesTheyExpandTo) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = flat_view();
  // A square outline through pixel centres 10 and 50: a strip of three sides, then a loop.
  InlineMesh m;
  m.positions = {ndc_x(10), ndc_y(10), 0, ndc_x(50), ndc_y(10), 0,
                 ndc_x(50), ndc_y(50), 0, ndc_x(10), ndc_y(50), 0};
  m.topology = Topology::line_strip;
  scene.objects.push_back(mesh_object(m));
  auto strip = renderer.render(scene);
  ASSERT_TRUE(strip) << strip.error().message;
  EXPECT_EQ(strip->stats.lines, 3u);
  EXPECT_NEAR(strip->image.pixel(30, 10)[0], head_on_red(30, 10), 1);  // top side
  EXPECT_NEAR(strip->image.pixel(50, 30)[0], head_on_red(50, 30), 1);  // right side
  EXPECT_NEAR(strip->image.pixel(30, 50)[0], head_on_red(30, 50), 1);  // bottom side
  EXPECT_EQ(strip->image.pixel(10, 30)[0], 0);                         // no left side
  EXPECT_EQ(strip->image.pixel(30, 30)[0], 0);                         // nothing inside
  std::get<InlineMesh>(scene.objects[0].mesh).topology = Topology::line_loop;
  auto loop = renderer.render(scene);
  ASSERT_TRUE(loop) << loop.error().message;
  EXPECT_EQ(loop->stats.lines, 4u);
  EXPECT_NEAR(loop->image.pixel(10, 30)[0], head_on_red(10, 30), 1);  // the closing side
  EXPECT_EQ(loop->image.pixel(30, 30)[0], 0);
}

TEST(Topology, LinesOfACustomProgramAreLinesToo) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = flat_view();
  CustomShaders shaders;
  shaders.vertex = R"(#version 330 core
in vec4 aPosition;
uniform mat4 uModelViewProjection;
void main() { gl_Position = uModelViewProjection * aPosition; }
)";
  shaders.fragment = R"(#version 330 core
out vec4 fragColor;
void main() { fragColor = vec4(0.0, 1.0, 0.0, 1.0); }
)";
  shaders.path = "/shaders";
  scene.shaders = shaders;
  scene.objects.push_back(mesh_object(row_line()));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  const auto lit = lit_pixels(out->image);
  EXPECT_GE(lit.size(), 47u);
  for (auto [x, y] : lit) EXPECT_EQ(y, 31) << "pixel " << x << "," << y;
  EXPECT_EQ(out->image.pixel(30, 31)[1], 255);
  EXPECT_EQ(out->stats.lines, 1u);
}

TEST(Topology, BlendedLinesAreDrawnOnce) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::egl_surfaceless);
  Renderer renderer(*ctx);
  Scene scene = flat_view();
  scene.background = {0.0, 0.0, 0.0, 0.0};
  scene.materials["default"].diffuse.a = 0.5;
  scene.objects.push_back(mesh_object(row_line()));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  // Once: alpha 0.5 over nothing (twice would give 0.75).
  EXPECT_NEAR(out->image.pixel(30, 31)[3], 128, 1);
  EXPECT_NEAR(out->image.pixel(30, 31)[0], 128, 1);
}

}  // namespace
}  // namespace shadepipe
