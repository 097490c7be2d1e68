// GL tier for glTF: an asset the test writes (a cube instanced by a two-node hierarchy,
// lit by a KHR_lights_punctual light) renders within 1 level of the same scene written as
// inline meshes, and instances of one mesh, or one asset parsed again, upload it once.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <numbers>
#include <string>

#include <shadepipe/gltf.hpp>
#include <shadepipe/renderer.hpp>

#include "gl_fixture.hpp"
#include "gltf_builder.hpp"
#include "protocol/request.hpp"

namespace shadepipe {
namespace {

using nlohmann::json;
using testing::difference;
using testing::GltfBuilder;

const Backend kBackends[] = {Backend::egl_device, Backend::egl_surfaceless, Backend::osmesa};

std::string backend_name(const ::testing::TestParamInfo<Backend>& info) {
  std::string s(to_string(info.param));
  for (char& c : s)
    if (c == '-') c = '_';
  return s;
}

class GltfGl : public ::testing::TestWithParam<Backend> {};

GltfBuilder asset() {
  GltfBuilder b;
  const auto c = testing::cube_arrays();
  const int pos = b.add_vec3(c.positions);
  const int nrm = b.add_vec3(c.normals);
  const int idx = b.add_u16_indices(c.indices);
  const int mat = b.add_material({{"name", "Teal"},
                                  {"pbrMetallicRoughness",
                                   {{"baseColorFactor", {0.2, 0.6, 0.6, 1.0}},
                                    {"metallicFactor", 0.0},
                                    {"roughnessFactor", 0.4}}}});
  const int mesh = b.add_mesh(pos, nrm, idx, mat);
  b.add_light({{"type", "point"}, {"intensity", 12.0}});
  b.add_node({{"name", "Base"}, {"mesh", mesh}, {"children", {1}}, {"scale", {1.2, 0.4, 1.2}}});
  b.add_node({{"name", "Top"},
              {"mesh", mesh},
              {"translation", {0, 1.5, 0}},
              {"rotation", {0, std::sin(std::numbers::pi / 8), 0, std::cos(std::numbers::pi / 8)}},
              {"scale", {0.5, 1.5, 0.5}}});
  b.add_node({{"name", "Lamp"},
              {"translation", {2, 3, 2.5}},
              {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  b.add_scene({0, 2});
  return b;
}

json matrix_json(const glm::dmat4& m) {
  json out = json::array();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out.push_back(m[c][r]);
  return out;
}

/// The asset's scene written out by hand as a request with inline meshes.
json inline_request() {
  const auto c = testing::cube_arrays();
  const json mesh = {{"positions", std::vector<double>(c.positions.begin(), c.positions.end())},
                     {"normals", std::vector<double>(c.normals.begin(), c.normals.end())},
                     {"indices", std::vector<int>(c.indices.begin(), c.indices.end())}};
  const glm::dmat4 base = glm::scale(glm::dmat4(1.0), glm::dvec3(1.2, 0.4, 1.2));
  const glm::dmat4 top = base * glm::translate(glm::dmat4(1.0), glm::dvec3(0, 1.5, 0)) *
                         glm::rotate(glm::dmat4(1.0), std::numbers::pi / 4, glm::dvec3(0, 1, 0)) *
                         glm::scale(glm::dmat4(1.0), glm::dvec3(0.5, 1.5, 0.5));
  const double s = 2.0 / std::pow(0.4, 4) - 2.0;
  return {{"width", 128},
          {"height", 128},
          {"camera", {{"eye", {2.5, 2, 3.5}}, {"target", {0, 0.3, 0}}}},
          {"materials",
           {{"a/Teal",
             {{"ambient", {0.2, 0.6, 0.6}},
              {"diffuse", {0.2, 0.6, 0.6, 1}},
              {"specular", {0.04, 0.04, 0.04}},
              {"shininess", s}}}}},
          {"lights",
           {{{"position", {2, 3, 2.5, 1}},
             {"ambient", {0, 0, 0}},
             {"diffuse", {1, 1, 1}},
             {"specular", {1, 1, 1}},
             // The lamp's 12 cd exposed for itself (api/REQUEST.md, "glTF lights"): the
             // asset's box is x, z in [-0.6, 0.6] (Base), y in [-0.2, 0.9] (Top: 0.4 *
             // (1.5 + 0.75)), so the lamp is |(1.4, 2.1, 1.9)| = sqrt(9.98) from it: c2 =
             // (12 / 9.98) / 12.
             {"attenuation", {0, 0, 1.0 / 9.98}}}}},
          {"objects",
           {{{"name", "a/Base/0"},
             {"mesh", mesh},
             {"material", "a/Teal"},
             {"transform", {{"matrix", matrix_json(base)}}}},
            {{"name", "a/Top/0"},
             {"mesh", mesh},
             {"material", "a/Teal"},
             {"transform", {{"matrix", matrix_json(top)}}}}}}};
}

json gltf_request() {
  return {{"width", 128},
          {"height", 128},
          {"camera", {{"eye", {2.5, 2, 3.5}}, {"target", {0, 0.3, 0}}}},
          {"objects", {{{"name", "a"}, {"mesh", {{"gltf", {{"blob", 0}}}}}}}}};
}

Scene parse_scene(const json& j, const std::vector<std::uint8_t>& blob = {}) {
  const std::span<const std::uint8_t> spans[] = {blob};
  auto r = server::parse_request(j, {}, blob.empty() ? server::Blobs{} : server::Blobs(spans));
  if (!r) {
    ADD_FAILURE() << r.error().message;
    return {};
  }
  return r->scene;
}

TEST_P(GltfGl, AssetRendersWithinOneLevelOfTheInlineScene) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx);
  const Scene from_gltf = parse_scene(gltf_request(), asset().glb());
  const Scene by_hand = parse_scene(inline_request());
  auto a = renderer.render(from_gltf);
  ASSERT_TRUE(a) << a.error().message;
  // Two instances of one mesh: one upload.
  EXPECT_EQ(a->stats.mesh_misses, 1);
  EXPECT_EQ(a->stats.mesh_hits, 1);
  auto b = renderer.render(by_hand);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_EQ(b->stats.mesh_misses, 0);  // the same geometry, already uploaded
  // 1 level: the two scenes differ only in how their matrices were composed (double in
  // both, but in a different order), which can move a float by one ulp.
  const auto d = difference(a->image, b->image, 1);
  EXPECT_LE(d.max, 1);
  if (d.max > 1) testing::write_failure_images("gltf_vs_inline", a->image, b->image);
  std::size_t lit = 0;
  for (std::size_t i = 0; i < a->image.rgba.size(); i += 4)
    if (a->image.rgba[i + 1] > 20) ++lit;
  EXPECT_GT(lit, 1000u) << "the asset did not render";
}

TEST_P(GltfGl, TheSameAssetParsedAgainHitsTheMeshCache) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx);
  const auto glb = asset().glb();
  auto first = renderer.render(parse_scene(gltf_request(), glb));
  ASSERT_TRUE(first) << first.error().message;
  auto second = renderer.render(parse_scene(gltf_request(), glb));
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(second->stats.mesh_misses, 0);
  EXPECT_EQ(second->stats.mesh_hits, 2);
}

INSTANTIATE_TEST_SUITE_P(Backends, GltfGl, ::testing::ValuesIn(kBackends), backend_name);

}  // namespace
}  // namespace shadepipe
