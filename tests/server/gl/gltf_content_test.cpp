// GL tier for what glTF assets bring beyond lit triangles, through the request parser as a
// client sends them: POINTS and LINE_STRIP primitives drawn in their COLOR_0, vertex colours
// modulating the diffuse and ambient colours, a base colour texture (with its sampler and
// KHR_texture_transform) modulating the diffuse colour, the physical light units of
// KHR_lights_punctual within a level of the float64 reference renderer, and a fitted camera.
// The scenes are lit so that a pixel's value is the colour under test itself: a parallel
// light along the view (N . L = 1), with no specular term.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include <shadepipe/png.hpp>
#include <shadepipe/reference.hpp>
#include <shadepipe/renderer.hpp>

#include "gl_fixture.hpp"
#include "gltf_builder.hpp"
#include "protocol/request.hpp"

namespace shadepipe {
namespace {

using nlohmann::json;
using testing::GltfBuilder;

Scene parse_scene(json j, const std::vector<std::uint8_t>& blob) {
  const std::span<const std::uint8_t> spans[] = {blob};
  j["objects"] = {{{"name", "a"}, {"mesh", {{"gltf", {{"blob", 0}}}}}}};
  auto r = server::parse_request(j, {}, server::Blobs(spans));
  if (!r) {
    ADD_FAILURE() << r.error().message;
    return {};
  }
  return r->scene;
}

/// 33 x 33 pixels over [-1, 1]^2 of the z = 0 plane (pixel (16, 16) sees the origin), lit
/// by `light` (default: diffuse only, along the view).
json flat_view(json light = {
                   {"position", {0, 0, 1, 0}}, {"ambient", {0, 0, 0}}, {"specular", {0, 0, 0}}}) {
  return {{"width", 33},
          {"height", 33},
          {"camera",
           {{"projection", "orthographic"}, {"eye", {0, 0, 5}}, {"ortho_height", 2}, {"far", 10}}},
          {"lights", {light}}};
}

/// A white plastic material (kd = ka = 1, ks 0.04 by the mapping).
json white() {
  return {{"name", "White"},
          {"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0}}}};
}

std::array<int, 3> rgb(const Image& im, int x, int y) {
  const std::uint8_t* p = im.pixel(x, y);
  return {p[0], p[1], p[2]};
}

Image render(Renderer& renderer, const Scene& scene) {
  auto out = renderer.render(scene);
  if (!out) {
    ADD_FAILURE() << out.error().message;
    return {};
  }
  return out->image;
}

TEST(GltfContentGl, PointsAndLinesAreDrawnInTheirVertexColours) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  GltfBuilder b;
  const int mat = b.add_material(white());
  // A point at the origin (pixel (16, 16)), red; a line strip along row 8 (y = 1 - 17/33,
  // through the pixel centres), green.
  const int point = b.add_vec3({0, 0, 0});
  const int red = b.add_vec3({1, 0, 0});
  const float row = 1.0f - 17.0f / 33.0f;
  const int strip = b.add_vec3({-0.8f, row, 0, 0, row, 0, 0.8f, row, 0});
  const int green = b.add_vec3({0, 1, 0, 0, 1, 0, 0, 1, 0});
  const int points = b.add_primitive(
      {{"attributes", {{"POSITION", point}, {"COLOR_0", red}}}, {"mode", 0}, {"material", mat}});
  const int lines = b.add_primitive(
      {{"attributes", {{"POSITION", strip}, {"COLOR_0", green}}}, {"mode", 3}, {"material", mat}});
  b.add_node({{"mesh", points}});
  b.add_node({{"mesh", lines}});
  b.add_scene({0, 1});
  const Image im = render(renderer, parse_scene(flat_view(), b.glb()));
  ASSERT_EQ(im.width, 33);
  EXPECT_EQ(rgb(im, 16, 16), (std::array<int, 3>{255, 0, 0}));
  // Lines have no normals: N = V = normalize(-p), so with the light along the view the
  // diffuse factor is dot(V, (0, 0, 1)) = 5 / |p| at eye-space p = (x, row, -5).
  for (int x = 6; x <= 26; x += 4) {
    const double xw = (x + 0.5) / 33.0 * 2.0 - 1.0;
    const double g = 255.0 * 5.0 / std::sqrt(xw * xw + row * row + 25.0);
    const std::array<int, 3> c = rgb(im, x, 8);
    EXPECT_EQ(c[0], 0) << x;
    EXPECT_NEAR(c[1], g, 1.0) << x;
    EXPECT_EQ(c[2], 0) << x;
  }
  EXPECT_EQ(rgb(im, 16, 4), (std::array<int, 3>{0, 0, 0}));
  EXPECT_EQ(rgb(im, 16, 24), (std::array<int, 3>{0, 0, 0}));
}

/// A square over [-1, 1]^2 at z = 0 facing +z, with per-vertex `colour` (may be null) and
/// texture coordinates (0, 0) at the top left, (1, 1) at the bottom right.
GltfBuilder square(const json& material, const std::vector<float>& colour = {}) {
  GltfBuilder b;
  const int mat = b.add_material(material);
  json attributes = {
      {"POSITION", b.add_vec3({-1, 1, 0, 1, 1, 0, 1, -1, 0, -1, -1, 0})},
      {"NORMAL", b.add_vec3({0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1})},
      {"TEXCOORD_0", b.add_array(std::vector<float>{0, 0, 1, 0, 1, 1, 0, 1}, 5126, "VEC2", 2)}};
  if (!colour.empty()) {
    std::vector<float> four;
    for (int k = 0; k < 4; ++k) four.insert(four.end(), colour.begin(), colour.end());
    attributes["COLOR_0"] =
        b.add_array(four, 5126, colour.size() == 4 ? "VEC4" : "VEC3", colour.size());
  }
  b.add_node({{"mesh", b.add_primitive({{"attributes", attributes},
                                        {"indices", b.add_u16_indices({0, 3, 2, 0, 2, 1})},
                                        {"material", mat}})}});
  b.add_scene({0});
  return b;
}

TEST(GltfContentGl, VertexColoursModulateTheDiffuseAndAmbientColours) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  const auto blob = square(white(), {0.5f, 1.0f, 0.2f}).glb();
  // Diffuse only: kd * colour * N.L = (0.5, 1, 0.2) -> 128, 255, 51.
  const Image diffuse = render(renderer, parse_scene(flat_view(), blob));
  ASSERT_EQ(diffuse.width, 33);
  EXPECT_EQ(rgb(diffuse, 16, 16), (std::array<int, 3>{128, 255, 51}));
  EXPECT_EQ(rgb(diffuse, 3, 29), (std::array<int, 3>{128, 255, 51}));
  // Ambient only: ka * colour * La with La = 0.5: (0.25, 0.5, 0.1) -> 64, 128, 26.
  const Image ambient = render(renderer, parse_scene(flat_view({{"position", {0, 0, 1, 0}},
                                                                {"ambient", {0.5, 0.5, 0.5}},
                                                                {"diffuse", {0, 0, 0}},
                                                                {"specular", {0, 0, 0}}}),
                                                     blob));
  EXPECT_EQ(rgb(ambient, 16, 16), (std::array<int, 3>{64, 128, 26}));
}

/// 2 x 2 opaque texels: red, green / blue, white.
std::vector<std::uint8_t> checker_png() {
  Image im;
  im.width = im.height = 2;
  im.rgba = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255};
  return encode_png(im).value();
}

GltfBuilder textured_square(const json& texture_info) {
  json material = white();
  material["pbrMetallicRoughness"]["baseColorTexture"] = texture_info;
  GltfBuilder b = square(material);
  const int image = b.add_image(checker_png(), "image/png");
  const int sampler = b.add_sampler({{"magFilter", 9728}, {"minFilter", 9728}});
  b.add_texture({{"source", image}, {"sampler", sampler}});
  return b;
}

TEST(GltfContentGl, BaseColourTextureModulatesTheDiffuseColour) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  // Texture coordinate (0, 0) is the first texel of the image's top row: red at the top
  // left. Nearest filtering: each quadrant one texel.
  const Image plain =
      render(renderer, parse_scene(flat_view(), textured_square({{"index", 0}}).glb()));
  ASSERT_EQ(plain.width, 33);
  EXPECT_EQ(rgb(plain, 8, 8), (std::array<int, 3>{255, 0, 0}));
  EXPECT_EQ(rgb(plain, 24, 8), (std::array<int, 3>{0, 255, 0}));
  EXPECT_EQ(rgb(plain, 8, 24), (std::array<int, 3>{0, 0, 255}));
  EXPECT_EQ(rgb(plain, 24, 24), (std::array<int, 3>{255, 255, 255}));
  // KHR_texture_transform: u + 0.5 (repeat) swaps the columns.
  const Image moved = render(
      renderer,
      parse_scene(
          flat_view(),
          textured_square(
              {{"index", 0}, {"extensions", {{"KHR_texture_transform", {{"offset", {0.5, 0}}}}}}})
              .glb()));
  EXPECT_EQ(rgb(moved, 8, 8), (std::array<int, 3>{0, 255, 0}));
  EXPECT_EQ(rgb(moved, 24, 24), (std::array<int, 3>{0, 0, 255}));
  // A factor multiplies the texel: base colour (0.5, 1, 1) halves the red.
  GltfBuilder half = textured_square({{"index", 0}});
  half.doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = {0.5, 1, 1, 1};
  const Image factor = render(renderer, parse_scene(flat_view(), half.glb()));
  EXPECT_EQ(rgb(factor, 8, 8), (std::array<int, 3>{128, 0, 0}));
}

/// The Khronos light samples' ground (10 x 10, grey 0.8) under three coloured 450 cd point
/// lights 1 above it, seen from straight above.
std::vector<std::uint8_t> point_lights_asset() {
  GltfBuilder b;
  const int mat = b.add_material(
      {{"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.8, 0.8, 1}}, {"metallicFactor", 0}}}});
  b.add_node({{"mesh", b.add_mesh(b.add_vec3({-5, 0, -5, 5, 0, -5, 5, 0, 5, -5, 0, 5}),
                                  b.add_vec3({0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0}),
                                  b.add_u16_indices({0, 2, 1, 0, 3, 2}), mat)}});
  const double r3 = std::sqrt(3.0);
  const double at[3][2] = {{2, 0}, {-1, -r3}, {-1, r3}};
  std::vector<int> roots = {0};
  for (int i = 0; i < 3; ++i) {
    json colour = {0, 0, 0};
    colour[static_cast<std::size_t>(i)] = 1;
    const int l = b.add_light({{"type", "point"}, {"color", colour}, {"intensity", 450}});
    roots.push_back(b.add_node({{"translation", {at[i][0], 1, at[i][1]}},
                                {"extensions", {{"KHR_lights_punctual", {{"light", l}}}}}}));
  }
  b.add_scene(roots);
  b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  return b.glb();
}

TEST(GltfContentGl, PhysicalLightUnitsRenderLikeTheReference) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  json view = {{"width", 65},
               {"height", 65},
               {"camera",
                {{"projection", "orthographic"},
                 {"eye", {2, 20, 0}},
                 {"target", {2, 0, 0}},
                 {"up", {0, 0, -1}},
                 {"ortho_height", 10},
                 {"far", 50}}}};
  const Scene scene = parse_scene(view, point_lights_asset());
  ASSERT_EQ(scene.lights.size(), 3u);
  const Image gl = render(renderer, scene);
  auto ref = render_reference(scene, ReferenceOptions{1, 0});
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  const Image expected = quantize(ref.value());
  const auto d = testing::difference(gl, expected, 1);
  EXPECT_LE(d.over, 0u) << "largest difference " << d.max;
  if (d.over > 0) testing::write_failure_images("gltf_light_units", gl, expected);
  // Under the red light: 0.8 + 0.04 (the unit light, N = L = H) = 0.84 -> 214.
  EXPECT_EQ(gl.pixel(32, 32)[0], 214);
  int saturated = 0;
  for (std::size_t k = 0; k < gl.rgba.size(); k += 4)
    saturated += gl.rgba[k] == 255 || gl.rgba[k + 1] == 255 || gl.rgba[k + 2] == 255;
  EXPECT_EQ(saturated, 0);
}

TEST(GltfContentGl, AFittedCameraRendersLikeTheReference) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  Renderer renderer(*ctx);
  Scene scene = default_scene();
  scene.width = scene.height = 96;
  std::get<SphereMesh>(scene.objects[0].mesh).exact = true;
  scene.camera.eye = {30, 20, 40};
  scene.camera.fit = true;
  const Image gl = render(renderer, scene);
  auto ref = render_reference(scene, ReferenceOptions{1, 0});
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  const auto d = testing::difference(gl, quantize(ref.value()), 1);
  EXPECT_LE(d.over, 8u) << "largest difference " << d.max;  // silhouette rounding, as exact_sphere
  // Fitted: the sphere reaches within 1/1.1 of the edges (96 / 2 / 1.1 = 43.6 pixels from the
  // centre), so the pixel 40 above the centre is covered, and the one 46 above is not.
  EXPECT_GT(gl.pixel(48, 8)[0], 0);
  EXPECT_EQ(gl.pixel(48, 2)[0], 0);
}

}  // namespace
}  // namespace shadepipe
