// glTF in requests: `"mesh": {"gltf": {"blob": N} | {"file": PATH}}` expands into one object
// per primitive instance, and each asset renders like the same scene written as inline
// meshes (compared structurally, and pixel for pixel with the float64 reference renderer).
// Overrides by name, camera choice, blob and asset-root rules, and error paths.
#include <gtest/gtest.h>

#include <unistd.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <variant>

#include <shadepipe/gltf.hpp>
#include <shadepipe/json/json_text.hpp>
#include <shadepipe/mesh.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/reference.hpp>

#include "gltf_builder.hpp"
#include "protocol/request.hpp"
#include "server/unit/request_parsing.hpp"

namespace shadepipe::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using shadepipe::testing::bytes_of;
using shadepipe::testing::GltfBuilder;

using testing::parse;
using testing::parse_fail;
using testing::parse_ok;

/// The cube of gltf_builder.hpp, node "Cube", material "Red".
GltfBuilder cube_builder() {
  GltfBuilder b;
  const auto c = shadepipe::testing::cube_arrays();
  const int pos = b.add_vec3(c.positions);
  const int nrm = b.add_vec3(c.normals);
  const int idx = b.add_u16_indices(c.indices);
  const int mat = b.add_material({{"name", "Red"},
                                  {"pbrMetallicRoughness",
                                   {{"baseColorFactor", {0.75, 0.25, 0.25, 1.0}},
                                    {"metallicFactor", 0.0},
                                    {"roughnessFactor", 0.5}}}});
  b.add_node({{"name", "Cube"}, {"mesh", b.add_mesh(pos, nrm, idx, mat)}});
  b.add_scene({0});
  return b;
}

/// The same cube as a request's inline mesh.
json cube_inline_mesh() {
  const auto c = shadepipe::testing::cube_arrays();
  return {{"positions", std::vector<double>(c.positions.begin(), c.positions.end())},
          {"normals", std::vector<double>(c.normals.begin(), c.normals.end())},
          {"indices", std::vector<int>(c.indices.begin(), c.indices.end())}};
}

/// The material the glTF "Red" maps to, written as a request material.
json red_material() {
  const double s = 2.0 / std::pow(0.5, 4) - 2.0;
  return {{"ambient", {0.75, 0.25, 0.25}},
          {"diffuse", {0.75, 0.25, 0.25, 1.0}},
          {"specular", {0.04, 0.04, 0.04}},
          {"shininess", s},
          {"emission", {0, 0, 0}}};
}

json matrix_json(const glm::dmat4& m) {
  json out = json::array();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out.push_back(m[c][r]);
  return out;
}

void expect_same_objects(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    const Object& x = a.objects[i];
    const Object& y = b.objects[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(content_hash(x.mesh), content_hash(y.mesh)) << x.name;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(x.model[c][r], y.model[c][r], 1e-12) << x.name;
    const Material* mx = a.material(x.material);
    const Material* my = b.material(y.material);
    ASSERT_TRUE(mx != nullptr && my != nullptr) << x.material << " / " << y.material;
    EXPECT_EQ(mx->diffuse, my->diffuse);
    EXPECT_EQ(mx->ambient, my->ambient);
    EXPECT_EQ(mx->specular, my->specular);
    EXPECT_EQ(mx->shininess, my->shininess);
    EXPECT_EQ(mx->emission, my->emission);
  }
}

/// Both scenes through the float64 reference renderer, 48 x 48: the same pixels.
void expect_same_render(Scene a, Scene b) {
  a.width = a.height = b.width = b.height = 48;
  auto ia = render_reference(a);
  auto ib = render_reference(b);
  ASSERT_TRUE(ia.ok()) << ia.error().message;
  ASSERT_TRUE(ib.ok()) << ib.error().message;
  ASSERT_EQ(ia->rgba.size(), ib->rgba.size());
  double worst = 0;
  bool any_lit = false;
  for (std::size_t k = 0; k < ia->rgba.size(); ++k) {
    worst = std::max(worst, std::abs(ia->rgba[k] - ib->rgba[k]));
    if (k % 4 != 3 && ia->rgba[k] > 0.05) any_lit = true;
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_TRUE(any_lit) << "the scene rendered black: the comparison proves nothing";
}

const json kCamera = {{"eye", {2.0, 1.5, 3.0}}, {"target", {0, 0, 0}}};

TEST(RequestGltf, CubeBlobRendersLikeTheInlineCube) {
  const Request g = parse_ok(
      {{"camera", kCamera}, {"objects", {{{"name", "box"}, {"mesh", {{"gltf", {{"blob", 0}}}}}}}}},
      {cube_builder().glb()});
  const Request i = parse_ok(
      {{"camera", kCamera},
       {"materials", {{"box/Red", red_material()}}},
       {"objects",
        {{{"name", "box/Cube/0"}, {"mesh", cube_inline_mesh()}, {"material", "box/Red"}}}}});
  ASSERT_EQ(g.scene.objects.size(), 1u);
  EXPECT_EQ(g.scene.objects[0].name, "box/Cube/0");
  EXPECT_EQ(g.scene.objects[0].material, "box/Red");
  EXPECT_EQ(g.object_sources, std::vector<std::size_t>{0});
  expect_same_objects(g.scene, i.scene);
  expect_same_render(g.scene, i.scene);
}

TEST(RequestGltf, TwoNodeHierarchyRendersLikeInlineObjectsWithMatrices) {
  GltfBuilder b = cube_builder();
  b.doc["nodes"] = json::array();
  b.add_node({{"name", "Base"},
              {"mesh", 0},
              {"children", {1}},
              {"translation", {-0.5, 0, 0}},
              {"scale", {1, 0.5, 1}}});
  b.add_node({{"name", "Top"},
              {"mesh", 0},
              {"translation", {1, 1, 0}},
              {"rotation", {0, std::sin(std::numbers::pi / 8), 0, std::cos(std::numbers::pi / 8)}},
              {"scale", {0.5, 0.5, 0.5}}});
  const glm::dmat4 object = glm::translate(glm::dmat4(1.0), glm::dvec3(0, -0.25, 0));
  const glm::dmat4 base = glm::translate(glm::dmat4(1.0), glm::dvec3(-0.5, 0, 0)) *
                          glm::scale(glm::dmat4(1.0), glm::dvec3(1, 0.5, 1));
  const glm::dmat4 top = base * glm::translate(glm::dmat4(1.0), glm::dvec3(1, 1, 0)) *
                         glm::rotate(glm::dmat4(1.0), std::numbers::pi / 4, glm::dvec3(0, 1, 0)) *
                         glm::scale(glm::dmat4(1.0), glm::dvec3(0.5));
  const Request g = parse_ok({{"camera", kCamera},
                              {"objects",
                               {{{"name", "pair"},
                                 {"mesh", {{"gltf", {{"blob", 0}}}}},
                                 {"transform", {{"translate", {0, -0.25, 0}}}}}}}},
                             {b.glb()});
  const Request i = parse_ok({{"camera", kCamera},
                              {"materials", {{"pair/Red", red_material()}}},
                              {"objects",
                               {{{"name", "pair/Base/0"},
                                 {"mesh", cube_inline_mesh()},
                                 {"material", "pair/Red"},
                                 {"transform", {{"matrix", matrix_json(object * base)}}}},
                                {{"name", "pair/Top/0"},
                                 {"mesh", cube_inline_mesh()},
                                 {"material", "pair/Red"},
                                 {"transform", {{"matrix", matrix_json(object * top)}}}}}}});
  expect_same_objects(g.scene, i.scene);
  expect_same_render(g.scene, i.scene);
  EXPECT_EQ(g.object_sources, (std::vector<std::size_t>{0, 0}));
}

GltfBuilder cube_with_lamp() {
  GltfBuilder b = cube_builder();
  b.add_light(
      {{"name", "Bulb"}, {"type", "point"}, {"color", {1.0, 0.9, 0.8}}, {"intensity", 9.0}});
  b.add_node({{"name", "Lamp"},
              {"translation", {1.5, 2, 2.5}},
              {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  b.doc["scenes"][0]["nodes"] = {0, 1};
  return b;
}

TEST(RequestGltf, PunctualLightRendersLikeTheRequestLight) {
  const Request g = parse_ok(
      {{"camera", kCamera}, {"objects", {{{"name", "box"}, {"mesh", {{"gltf", {{"blob", 0}}}}}}}}},
      {cube_with_lamp().glb()});
  // Without "lights", the asset's light replaces the default one.
  ASSERT_EQ(g.scene.lights.size(), 1u);
  // Exposed for itself (api/REQUEST.md, "glTF lights"): 9 cd at the distance from the lamp
  // to the cube's box, |(1, 1.5, 2)|, is the unit, so att = 1 / (c2 d^2), c2 = lux / 9.
  const double d = std::sqrt(1.0 * 1.0 + 1.5 * 1.5 + 2.0 * 2.0);
  const double lux = 9.0 / (d * d);
  const Request i = parse_ok(
      {{"camera", kCamera},
       {"materials", {{"box/Red", red_material()}}},
       {"lights",
        {{{"position", {1.5, 2, 2.5, 1}},
          {"ambient", {0, 0, 0}},
          {"diffuse", {1.0, 0.9, 0.8}},
          {"specular", {1.0, 0.9, 0.8}},
          {"attenuation", {0, 0, lux / 9.0}}}}},
       {"objects",
        {{{"name", "box/Cube/0"}, {"mesh", cube_inline_mesh()}, {"material", "box/Red"}}}}});
  const Light& a = g.scene.lights[0];
  const Light& b = i.scene.lights[0];
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.diffuse, b.diffuse);
  EXPECT_EQ(a.specular, b.specular);
  EXPECT_EQ(a.ambient, b.ambient);
  EXPECT_EQ(a.attenuation, b.attenuation);
  EXPECT_EQ(a.space, LightSpace::world);
  expect_same_render(g.scene, i.scene);
}

TEST(RequestGltf, AssetLightsMoveWithTheObjectAndFollowTheRequestsLights) {
  const Request g = parse_ok({{"lights", {{{"position", {0, 5, 0, 1}}}}},
                              {"objects",
                               {{{"name", "box"},
                                 {"mesh", {{"gltf", {{"blob", 0}}}}},
                                 {"transform", {{"translate", {10, 0, 0}}}}}}}},
                             {cube_with_lamp().glb()});
  ASSERT_EQ(g.scene.lights.size(), 2u);
  EXPECT_EQ(g.scene.lights[0].position, glm::dvec4(0, 5, 0, 1));
  EXPECT_EQ(g.scene.lights[1].position, glm::dvec4(11.5, 2, 2.5, 1));
  const Request none = parse_ok(
      {{"objects", {{{"name", "box"}, {"mesh", {{"gltf", {{"blob", 0}}}, {"lights", false}}}}}}},
      {cube_with_lamp().glb()});
  ASSERT_EQ(none.scene.lights.size(), 1u);  // the default light
  EXPECT_EQ(none.scene.lights[0].position, Light{}.position);
  // A warning about the asset's lights goes with them.
  GltfBuilder ranged = cube_with_lamp();
  ranged.doc["extensions"]["KHR_lights_punctual"]["lights"][0]["range"] = 5;
  const json box = {{"name", "box"}, {"mesh", {{"gltf", {{"blob", 0}}}}}};
  EXPECT_EQ(parse_ok({{"objects", {box}}}, {ranged.glb()}).warnings,
            (std::vector<std::string>{
                "object \"box\" (/objects/0): glTF /extensions/KHR_lights_punctual/lights/0/range: "
                "the range is not applied: the light falls off with the inverse square of the "
                "distance at every distance"}));
  json unlit = box;
  unlit["mesh"]["lights"] = false;
  EXPECT_TRUE(parse_ok({{"objects", {unlit}}}, {ranged.glb()}).warnings.empty());
}

TEST(RequestGltf, MaterialsAndLightsAreOverriddenByName) {
  const Request g =
      parse_ok({{"materials", {{"box/Red", {{"shininess", 100}}}}},
                {"lights", {{{"name", "box/Lamp"}, {"diffuse", {0.5, 0.5, 0.5}}}}},
                {"objects", {{{"name", "box"}, {"mesh", {{"gltf", {{"blob", 0}}}}}}}}},
               {cube_with_lamp().glb()});
  const Material& m = g.scene.materials.at("box/Red");
  EXPECT_EQ(m.shininess, 100.0);
  EXPECT_EQ(glm::dvec3(m.diffuse), glm::dvec3(0.75, 0.25, 0.25));  // the rest from the asset
  ASSERT_EQ(g.scene.lights.size(), 1u);
  EXPECT_EQ(g.scene.lights[0].diffuse, glm::dvec3(0.5));
  EXPECT_EQ(g.scene.lights[0].specular, glm::dvec3(1.0, 0.9, 0.8));
  EXPECT_EQ(g.scene.lights[0].position, glm::dvec4(1.5, 2, 2.5, 1));

  // The object's material replaces the asset's on every primitive.
  const Request all = parse_ok({{"materials", {{"chalk", {{"diffuse", {1, 1, 1}}}}}},
                                {"objects",
                                 {{{"name", "box"},
                                   {"mesh", {{"gltf", {{"blob", 0}}}}},
                                   {"material", "chalk"},
                                   {"shading", "flat"}}}}},
                               {cube_with_lamp().glb()});
  EXPECT_EQ(all.scene.objects.at(0).material, "chalk");
  EXPECT_EQ(all.scene.objects.at(0).shading, Shading::flat);
}

TEST(RequestGltf, AssetTexturesAndWarningsJoinTheRequestUnderTheObjectsName) {
  GltfBuilder b = cube_builder();
  Image texel;
  texel.width = texel.height = 1;
  texel.rgba = {10, 20, 30, 255};
  auto png = encode_png(texel);
  ASSERT_TRUE(png.ok());
  const int image = b.add_image(png.value(), "image/png");
  b.add_texture({{"name", "Paint"}, {"source", image}});
  b.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
  b.doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] =
      b.add_array(std::vector<float>(48, 0.5f), 5126, "VEC2", 2);
  b.doc["animations"] = {{{"channels", json::array()}}};
  const std::vector<std::vector<std::uint8_t>> blobs{b.glb(), b.glb()};
  const Request r = parse_ok({{"materials", {{"a/Red", {{"shininess", 5}}}}},
                              {"objects",
                               {{{"name", "a"}, {"mesh", {{"gltf", {{"blob", 0}}}}}},
                                {{"name", "b"}, {"mesh", {{"gltf", {{"blob", 1}}}}}}}}},
                             blobs);
  ASSERT_EQ(r.scene.textures.size(), 2u);
  EXPECT_EQ(r.scene.textures.at("a/Paint").image->rgba, texel.rgba);
  EXPECT_EQ(r.scene.textures.at("b/Paint").image->rgba, texel.rgba);
  // The asset's material points at its own object's texture, also when overridden.
  EXPECT_EQ(r.scene.materials.at("a/Red").diffuse_texture, "a/Paint");
  EXPECT_EQ(r.scene.materials.at("a/Red").shininess, 5.0);
  EXPECT_EQ(r.scene.materials.at("b/Red").diffuse_texture, "b/Paint");
  EXPECT_EQ(r.warnings,
            (std::vector<std::string>{
                "object \"a\" (/objects/0): glTF /animations/0: animations are not played; the "
                "asset is drawn in its rest pose",
                "object \"b\" (/objects/1): glTF /animations/0: animations are not played; the "
                "asset is drawn in its rest pose"}));
  // Decoded images count towards --max-asset-bytes per asset: 64 x 64 RGBA is 16 KiB, its
  // PNG and the GLB a small part of that.
  GltfBuilder big = cube_builder();
  Image plain;
  plain.width = plain.height = 64;
  plain.rgba.assign(64 * 64 * 4, 200);
  big.add_texture({{"source", big.add_image(encode_png(plain).value(), "image/png")}});
  big.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
  RequestLimits small;
  small.max_asset_bytes = 8192;
  ASSERT_LT(big.glb().size(), small.max_asset_bytes);
  const Error e =
      parse_fail({{"objects", {{{"mesh", {{"gltf", {{"blob", 0}}}}}}}}}, {big.glb()}, {}, small);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/objects/0/mesh/gltf/blob");
  EXPECT_NE(e.message.find("/images/0: the image is 64 x 64"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("--max-asset-bytes 8192 per asset or file, and of decoded images"),
            std::string::npos)
      << e.message;
}

TEST(RequestGltf, NamesUnderAnAssetsPrefixMustExist) {
  const std::vector<std::vector<std::uint8_t>> blobs{cube_with_lamp().glb()};
  const json object = {{"name", "box"}, {"mesh", {{"gltf", {{"blob", 0}}}}}};
  Error e =
      parse_fail({{"materials", {{"box/Rde", json::object()}}}, {"objects", {object}}}, blobs);
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/materials/box~1Rde");
  EXPECT_NE(e.message.find("did you mean \"box/Red\""), std::string::npos) << e.message;
  e = parse_fail({{"lights", {{{"name", "box/Lmap"}}}}, {"objects", {object}}}, blobs);
  EXPECT_EQ(e.path, "/lights/0/name");
  EXPECT_NE(e.message.find("did you mean \"box/Lamp\""), std::string::npos) << e.message;
  // A plain light name is only a label.
  EXPECT_TRUE(parse({{"lights", {{{"name", "key"}}}}, {"objects", {object}}}, blobs).ok());
}

TEST(RequestGltf, CameraComesFromTheAssetByIndexOrName) {
  GltfBuilder b = cube_builder();
  b.add_camera(
      {{"type", "perspective"}, {"perspective", {{"yfov", 0.6}, {"znear", 0.5}, {"zfar", 50.0}}}});
  b.add_node({{"name", "Cam"}, {"translation", {0, 0, 4}}, {"camera", 0}});
  b.doc["scenes"][0]["nodes"] = {0, 1};
  const std::vector<std::vector<std::uint8_t>> blobs{b.glb()};
  const json objects = {{{"name", "box"},
                         {"mesh", {{"gltf", {{"blob", 0}}}}},
                         {"transform", {{"translate", {0, 1, 0}}}}}};
  const Request g = parse_ok({{"camera", {{"gltf", 0}}}, {"objects", objects}}, blobs);
  const Camera& c = g.scene.camera;
  EXPECT_EQ(c.eye, glm::dvec3(0, 1, 4));
  EXPECT_EQ(c.target, glm::dvec3(0, 1, 3));
  EXPECT_NEAR(c.fov_y_deg, 0.6 * 180 / std::numbers::pi, 1e-12);
  EXPECT_EQ(c.near, 0.5);
  EXPECT_EQ(c.far, 50.0);
  const Request named =
      parse_ok({{"camera", {{"gltf", "box/Cam"}, {"far", 20}}}, {"objects", objects}}, blobs);
  EXPECT_EQ(named.scene.camera.eye, glm::dvec3(0, 1, 4));
  EXPECT_EQ(named.scene.camera.far, 20.0);  // request fields override the asset's
  const Request same = parse_ok({{"camera",
                                  {{"eye", {0, 1, 4}},
                                   {"target", {0, 1, 3}},
                                   {"fov_y_deg", 0.6 * 180 / std::numbers::pi},
                                   {"near", 0.5},
                                   {"far", 50}}},
                                 {"materials", {{"box/Red", red_material()}}},
                                 {"objects",
                                  {{{"name", "box/Cube/0"},
                                    {"mesh", cube_inline_mesh()},
                                    {"material", "box/Red"},
                                    {"transform", {{"translate", {0, 1, 0}}}}}}}});
  expect_same_render(g.scene, same.scene);

  Error e = parse_fail({{"camera", {{"gltf", 1}}}, {"objects", objects}}, blobs);
  EXPECT_EQ(e.path, "/camera/gltf");
  e = parse_fail({{"camera", {{"gltf", "box/Cma"}}}, {"objects", objects}}, blobs);
  EXPECT_NE(e.message.find("did you mean \"box/Cam\""), std::string::npos) << e.message;
  e = parse_fail({{"camera", {{"gltf", 0}}}});
  EXPECT_EQ(e.path, "/camera/gltf");
}

TEST(RequestGltf, BlobAndFileReferencesAreChecked) {
  const json blob1 = {{"objects", {{{"name", "a"}, {"mesh", {{"gltf", {{"blob", 1}}}}}}}}};
  Error e = parse_fail(blob1, {cube_builder().glb()});
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/objects/0/mesh/gltf/blob");
  e = parse_fail({{"objects", {{{"mesh", {{"gltf", json::object()}}}}}}});
  EXPECT_EQ(e.path, "/objects/0/mesh/gltf");
  e = parse_fail({{"objects", {{{"mesh", {{"gltf", {{"blob", 0}, {"file", "a.glb"}}}}}}}}},
                 {cube_builder().glb()});
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  e = parse_fail({{"objects", {{{"mesh", {{"gltf", {{"blb", 0}}}}}}}}});
  EXPECT_EQ(e.path, "/objects/0/mesh/gltf/blb");
  EXPECT_NE(e.message.find("did you mean \"blob\""), std::string::npos);
  e = parse_fail({{"objects", {{{"mesh", {{"gltf", {{"blob", 0}}}, {"scnee", 0}}}}}}},
                 {cube_builder().glb()});
  EXPECT_EQ(e.path, "/objects/0/mesh/scnee");
  // No asset root: file references are refused.
  e = parse_fail({{"objects", {{{"mesh", {{"gltf", {{"file", "models/cube.glb"}}}}}}}}});
  EXPECT_EQ(e.code, ErrorCode::asset_denied);
  EXPECT_EQ(e.path, "/objects/0/mesh/gltf/file");
}

TEST(RequestGltf, FilesResolveBeneathTheAssetRoot) {
  const fs::path root =
      fs::temp_directory_path() / ("shadepipe-assets-" + std::to_string(::getpid()));
  fs::create_directories(root / "models");
  GltfBuilder b = cube_builder();
  {
    std::ofstream(root / "models" / "cube.bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(b.bin.data()),
               static_cast<std::streamsize>(b.bin.size()));
    std::ofstream(root / "models" / "cube.gltf") << b.gltf("cube.bin");
  }
  ParseContext context;
  context.asset_root = root.string();
  const json request = {
      {"objects",
       {{{"name", "box"}, {"mesh", {{"gltf", {{"file", "models/cube.gltf"}}}, {"scene", 0}}}}}}};
  const Request r = parse_ok(request, {}, context);
  EXPECT_EQ(r.scene.objects.size(), 1u);
  Error e =
      parse_fail({{"objects", {{{"mesh", {{"gltf", {{"file", "../etc/passwd"}}}}}}}}}, {}, context);
  EXPECT_EQ(e.code, ErrorCode::asset_denied);
  EXPECT_EQ(e.path, "/objects/0/mesh/gltf/file");
  e = parse_fail({{"objects", {{{"mesh", {{"gltf", {{"file", "models/none.glb"}}}}}}}}}, {},
                 context);
  EXPECT_EQ(e.code, ErrorCode::io_error);
  // The parse cache: the second request with the same asset parses nothing.
  GltfCache cache;
  context.gltf_cache = &cache;
  parse_ok(request, {}, context);
  parse_ok(request, {}, context);
  EXPECT_EQ(cache.hits(), 1u);
  EXPECT_EQ(cache.misses(), 1u);
  fs::remove_all(root);
}

TEST(RequestGltf, InvalidAssetsNameTheGltfPath) {
  GltfBuilder b = cube_builder();
  b.doc["accessors"][0]["byteOffset"] = 1000;
  const Error e = parse_fail({{"objects", {{{"mesh", {{"gltf", {{"blob", 0}}}}}}}}}, {b.glb()});
  EXPECT_EQ(e.code, ErrorCode::invalid_gltf);
  EXPECT_EQ(e.path, "/objects/0/mesh/gltf/blob");
  EXPECT_NE(e.message.find("/accessors/0/byteOffset"), std::string::npos) << e.message;
  // The service goes on: the next request parses.
  EXPECT_TRUE(
      parse({{"objects", {{{"mesh", {{"gltf", {{"blob", 0}}}}}}}}}, {cube_builder().glb()}).ok());
}

TEST(RequestGltf, NamesDefaultToTheIndexAndMustStayUnique) {
  const std::vector<std::vector<std::uint8_t>> blobs{cube_builder().glb()};
  const Request r =
      parse_ok({{"objects", {{{"name", "ball"}}, {{"mesh", {{"gltf", {{"blob", 0}}}}}}}}}, blobs);
  ASSERT_EQ(r.scene.objects.size(), 2u);
  EXPECT_EQ(r.scene.objects[1].name, "1/Cube/0");
  EXPECT_EQ(r.scene.objects[1].material, "1/Red");
  EXPECT_EQ(r.object_sources, (std::vector<std::size_t>{0, 1}));
  const Error e = parse_fail(
      {{"objects",
        {{{"name", "box/Cube/0"}}, {{"name", "box"}, {"mesh", {{"gltf", {{"blob", 0}}}}}}}}},
      blobs);
  EXPECT_EQ(e.path, "/objects/1/name");
  // Lights may move with an expanded object.
  EXPECT_TRUE(parse({{"objects", {{{"name", "box"}, {"mesh", {{"gltf", {{"blob", 0}}}}}}}},
                     {"lights", {{{"space", "object:box/Cube/0"}}}}},
                    blobs)
                  .ok());
}

TEST(RequestGltf, LimitsCountTheExpandedScene) {
  GltfBuilder b = cube_builder();
  for (int k = 0; k < 4; ++k) b.add_node({{"mesh", 0}});
  b.doc["scenes"][0]["nodes"] = {0, 1, 2, 3, 4};
  RequestLimits limits;
  limits.max_objects = 3;
  Error e =
      parse_fail({{"objects", {{{"mesh", {{"gltf", {{"blob", 0}}}}}}}}}, {b.glb()}, {}, limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  limits = {};
  limits.max_triangles = 50;
  e = parse_fail({{"objects", {{{"mesh", {{"gltf", {{"blob", 0}}}}}}}}}, {b.glb()}, {}, limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  limits = {};
  limits.max_lights = 1;
  GltfBuilder lamps = cube_with_lamp();
  e = parse_fail({{"lights", {{{"position", {0, 1, 0, 1}}}}},
                  {"objects", {{{"mesh", {{"gltf", {{"blob", 0}}}}}}}}},
                 {lamps.glb()}, {}, limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/lights");
}

}  // namespace
}  // namespace shadepipe::server
