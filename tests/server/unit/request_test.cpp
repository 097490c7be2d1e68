// parse_request: request JSON onto the scene model, and one test per validation rule with
// the exact error code and JSON pointer it must give.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <variant>

#include <shadepipe/json/json_text.hpp>
#include <shadepipe/mesh.hpp>

#include "protocol/request.hpp"

namespace shadepipe::server {
namespace {

using nlohmann::json;

Result<Request> parse(const std::string& text, const RequestLimits& limits = {}) {
  auto j = parse_json_text(text);
  if (!j) return j.error();
  return parse_request(*j, limits);
}

Request parse_ok(const std::string& text, const RequestLimits& limits = {}) {
  auto r = parse(text, limits);
  if (!r.ok()) {
    ADD_FAILURE() << "rejected: " << r.error().message << " at " << r.error().path;
    return {};
  }
  return std::move(r).value();
}

Error parse_fail(const std::string& text, const RequestLimits& limits = {}) {
  auto r = parse(text, limits);
  if (r.ok()) {
    ADD_FAILURE() << "accepted, but should not have been: " << text;
    return {};
  }
  return r.error();
}

/// Expects `text` to fail with `code` at `path`.
#define EXPECT_REJECTED(text, expected_code, expected_path) \
  do {                                                      \
    const Error e_ = parse_fail(text);                      \
    EXPECT_EQ(e_.code, expected_code) << e_.message;        \
    EXPECT_EQ(e_.path, expected_path) << e_.message;        \
  } while (false)

#define EXPECT_INVALID(text, expected_path) \
  EXPECT_REJECTED(text, ErrorCode::invalid_request, expected_path)

/// A canonical benchmark request of bench/scenes/ (S1, S2), or "" when it cannot be read.
std::string read_canonical_scene(const std::string& name) {
  std::ifstream in(std::string(SHADEPIPE_SOURCE_DIR) + "/bench/scenes/" + name);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---- defaults and the canonical scenes -------------------------------------------------

TEST(Request, EmptyObjectIsTheDefaultScene) {
  const Request r = parse_ok("{}");
  const Scene expected = default_scene();
  const Scene& s = r.scene;
  EXPECT_TRUE(r.id.is_null());
  EXPECT_EQ(r.op, Op::render);
  EXPECT_EQ(r.backend, "");
  EXPECT_EQ(r.output.format, ImageFormat::png);
  EXPECT_EQ(r.output.compression, kPngFast);
  EXPECT_EQ(r.output.filter, PngFilter::automatic);
  EXPECT_EQ(r.output.encoding, OutputOptions::Encoding::binary);

  EXPECT_EQ(s.width, expected.width);
  EXPECT_EQ(s.height, expected.height);
  EXPECT_EQ(s.background, expected.background);
  EXPECT_EQ(s.camera.eye, expected.camera.eye);
  EXPECT_EQ(s.camera.target, expected.camera.target);
  EXPECT_EQ(s.camera.up, expected.camera.up);
  EXPECT_EQ(s.camera.fov_y_deg, expected.camera.fov_y_deg);
  EXPECT_EQ(s.camera.near, expected.camera.near);
  EXPECT_EQ(s.camera.far, expected.camera.far);
  EXPECT_EQ(s.shading, expected.shading);
  EXPECT_EQ(s.reflection, expected.reflection);
  EXPECT_EQ(s.polygon_mode, expected.polygon_mode);
  EXPECT_EQ(s.msaa, expected.msaa);
  EXPECT_EQ(s.global_ambient, expected.global_ambient);

  ASSERT_EQ(s.lights.size(), expected.lights.size());
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].position, expected.lights[0].position);
  EXPECT_EQ(s.lights[0].diffuse, expected.lights[0].diffuse);
  EXPECT_FALSE(s.lights[0].spot.has_value());

  ASSERT_EQ(s.objects.size(), expected.objects.size());
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].name, "ball");
  EXPECT_EQ(s.objects[0].name, expected.objects[0].name);
  EXPECT_EQ(s.objects[0].model, glm::dmat4(1.0));
  ASSERT_TRUE(std::holds_alternative<SphereMesh>(s.objects[0].mesh));
  EXPECT_EQ(std::get<SphereMesh>(s.objects[0].mesh).slices, 64);
  EXPECT_EQ(triangle_count(s.objects[0].mesh), triangle_count(expected.objects[0].mesh));

  const Material* m = s.material(s.objects[0].material);
  const Material* em = expected.material(expected.objects[0].material);
  ASSERT_NE(m, nullptr);
  ASSERT_NE(em, nullptr);
  EXPECT_EQ(m->diffuse, em->diffuse);
  EXPECT_EQ(m->shininess, em->shininess);
}

TEST(Request, CanonicalSceneS1) {
  const std::string text = read_canonical_scene("s1.json");
  ASSERT_FALSE(text.empty()) << "bench/scenes/s1.json cannot be read";
  const Request r = parse_ok(text);
  const Scene& s = r.scene;
  EXPECT_EQ(s.width, 512);
  EXPECT_EQ(s.msaa, 1);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].position, glm::dvec4(2, 2, 2, 1));
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].material, "red");
  EXPECT_EQ(s.materials.at("red").diffuse, glm::dvec4(0.8, 0.3, 0.3, 1.0));
  EXPECT_EQ(triangle_count(s.objects[0].mesh), triangle_count(SphereMesh{1.0, 64, 32}));
}

TEST(Request, CanonicalSceneS2) {
  const std::string text = read_canonical_scene("s2.json");
  ASSERT_FALSE(text.empty()) << "bench/scenes/s2.json cannot be read";
  const Request r = parse_ok(text);
  const Scene& s = r.scene;
  EXPECT_EQ(s.width, 1024);
  EXPECT_EQ(s.height, 1024);
  EXPECT_EQ(s.msaa, 4);
  EXPECT_EQ(s.global_ambient, glm::dvec3(0.2));
  ASSERT_EQ(s.lights.size(), 8u);
  int point = 0, spot = 0, parallel = 0;
  for (const Light& l : s.lights) {
    if (l.position.w == 0.0) {
      ++parallel;
    } else if (l.spot) {
      ++spot;
      EXPECT_EQ(l.spot->cutoff_deg, 20.0);
      EXPECT_EQ(l.spot->exponent, 8.0);
    } else {
      ++point;
      EXPECT_EQ(l.attenuation, glm::dvec3(1.0, 0.1, 0.01));
    }
  }
  EXPECT_EQ(point, 4);
  EXPECT_EQ(spot, 2);
  EXPECT_EQ(parallel, 2);
  EXPECT_EQ(s.lights[4].spot->direction, glm::dvec3(0, -3, -3));
  ASSERT_EQ(s.objects.size(), 1u);
  const std::size_t triangles = triangle_count(s.objects[0].mesh);
  EXPECT_EQ(triangles, triangle_count(SphereMesh{1.0, 512, 256}));
  EXPECT_GT(triangles, 250'000u);
  EXPECT_LT(triangles, 270'000u);
}

TEST(Request, EveryExampleParses) {
  const std::filesystem::path dir = std::filesystem::path(SHADEPIPE_SOURCE_DIR) / "examples";
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "no examples/ directory";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().filename().string());
    std::ifstream in(entry.path());
    std::ostringstream text;
    text << in.rdbuf();
    parse_ok(text.str());
    ++count;
  }
  if (count == 0) GTEST_SKIP() << "examples/ holds no requests";
}

// ---- every field maps ------------------------------------------------------------------

TEST(Request, TopLevelFields) {
  const Request r = parse_ok(R"({
    "id": "abc", "op": "info", "width": 64.0, "height": 32, "background": [0.1, 0.2, 0.3],
    "shading": "gouraud", "reflection": "phong", "polygon_mode": "line",
    "line_width": 2.5, "point_size": 3, "msaa": 8, "global_ambient": [0.1, 0.1, 0.1],
    "backend": "reference", "blobs": [10, 0],
    "output": {"format": "png", "compression": 12, "filter": "paeth", "encoding": "base64"}
  })");
  EXPECT_EQ(r.id, json("abc"));
  EXPECT_EQ(r.op, Op::info);
  EXPECT_EQ(r.scene.width, 64);
  EXPECT_EQ(r.scene.height, 32);
  EXPECT_EQ(r.scene.background, glm::dvec4(0.1, 0.2, 0.3, 1.0));
  EXPECT_EQ(r.scene.shading, Shading::gouraud);
  EXPECT_EQ(r.scene.reflection, Reflection::phong);
  EXPECT_EQ(r.scene.polygon_mode, PolygonMode::line);
  EXPECT_EQ(r.scene.line_width, 2.5);
  EXPECT_EQ(r.scene.point_size, 3.0);
  EXPECT_EQ(r.scene.msaa, 8);
  EXPECT_EQ(r.scene.global_ambient, glm::dvec3(0.1));
  EXPECT_EQ(r.backend, "reference");
  EXPECT_EQ(r.output.compression, 12);
  EXPECT_EQ(r.output.filter, PngFilter::paeth);
  EXPECT_EQ(r.output.encoding, OutputOptions::Encoding::base64);
  const PngOptions png = png_options(r.output);
  EXPECT_EQ(png.compression, 12);
  EXPECT_EQ(png.filter, PngFilter::paeth);
}

TEST(Request, IdIsEchoed) {
  EXPECT_EQ(parse_ok(R"({"id": 7})").id, json(7));
  EXPECT_TRUE(parse_ok(R"({"id": null})").id.is_null());
  EXPECT_INVALID(R"({"id": {"a": 1}})", "/id");
  EXPECT_EQ(request_id(json::parse(R"({"id": "x", "widht": 1})")), json("x"));
  EXPECT_TRUE(request_id(json::parse(R"({"id": [1]})")).is_null());
  EXPECT_TRUE(request_id(json::parse("[1]")).is_null());
}

TEST(Request, Camera) {
  const Request r = parse_ok(R"({"camera": {"projection": "orthographic", "eye": [1, 2, 3],
    "target": [0, 1, 0], "up": [0, 0, 1], "fov_y_deg": 60, "ortho_height": 4, "near": 0.5,
    "far": 50}})");
  const Camera& c = r.scene.camera;
  EXPECT_EQ(c.projection, Projection::orthographic);
  EXPECT_EQ(c.eye, glm::dvec3(1, 2, 3));
  EXPECT_EQ(c.target, glm::dvec3(0, 1, 0));
  EXPECT_EQ(c.up, glm::dvec3(0, 0, 1));
  EXPECT_EQ(c.fov_y_deg, 60.0);
  EXPECT_EQ(c.ortho_height, 4.0);
  EXPECT_EQ(c.near, 0.5);
  EXPECT_EQ(c.far, 50.0);
}

TEST(Request, LightFields) {
  const Request r = parse_ok(R"({"lights": [
    {"position": [2, 4, 6, 2], "space": "view", "ambient": [0, 0, 0], "diffuse": [0.5, 0.5, 0.5],
     "specular": [2, 2, 2], "attenuation": [0, 0, 1],
     "spot": {"direction": [0, -1, 0], "cutoff_deg": 90, "exponent": 0}},
    {"position": [0, 0, 1, 0], "space": "object:ball"},
    {"space": "world"}]})");
  const auto& l = r.scene.lights;
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[0].position, glm::dvec4(1, 2, 3, 1));  // (x, y, z) / w
  EXPECT_EQ(l[0].space, LightSpace::view);
  EXPECT_EQ(l[0].specular, glm::dvec3(2.0));
  EXPECT_EQ(l[0].attenuation, glm::dvec3(0, 0, 1));
  ASSERT_TRUE(l[0].spot.has_value());
  EXPECT_EQ(l[0].spot->direction, glm::dvec3(0, -1, 0));
  EXPECT_EQ(l[0].spot->cutoff_deg, 90.0);
  EXPECT_EQ(l[1].position, glm::dvec4(0, 0, 1, 0));
  EXPECT_EQ(l[1].space, LightSpace::object);
  EXPECT_EQ(l[1].space_object, "ball");
  EXPECT_EQ(l[2].space, LightSpace::world);
}

TEST(Request, NegativeWIsStillAPoint) {
  const Request r = parse_ok(R"({"lights": [{"position": [2, 4, 6, -2]}]})");
  EXPECT_EQ(r.scene.lights[0].position, glm::dvec4(-1, -2, -3, 1));
}

TEST(Request, EmptyLightsMeansNoLights) {
  EXPECT_TRUE(parse_ok(R"({"lights": []})").scene.lights.empty());
}

TEST(Request, EmptyObjectsMeansNoObjects) {
  EXPECT_TRUE(parse_ok(R"({"objects": []})").scene.objects.empty());
}

TEST(Request, MaterialsAndDefault) {
  const Request r = parse_ok(R"({
    "materials": {"glass": {"ambient": [0, 0, 0], "diffuse": [0.1, 0.2, 0.3, 0.5],
                            "specular": [0.5, 0.5, 0.5], "shininess": 0, "emission": [0.1, 0, 0]}},
    "objects": [{"name": "a", "material": "glass"}, {"name": "b"}, {"material": "default"}]})");
  const Scene& s = r.scene;
  ASSERT_EQ(s.objects.size(), 3u);
  const Material& glass = s.materials.at("glass");
  EXPECT_EQ(glass.diffuse, glm::dvec4(0.1, 0.2, 0.3, 0.5));
  EXPECT_EQ(glass.shininess, 0.0);
  EXPECT_EQ(glass.emission, glm::dvec3(0.1, 0, 0));
  EXPECT_EQ(s.objects[0].material, "glass");
  EXPECT_EQ(s.objects[1].material, "default");
  EXPECT_EQ(s.objects[2].name, "");
  EXPECT_FALSE(s.materials.contains("default"));
}

TEST(Request, DefaultMaterialCanBeRedefined) {
  const Request r = parse_ok(R"({"materials": {"default": {"shininess": 5}}})");
  EXPECT_EQ(r.scene.material("default")->shininess, 5.0);
}

TEST(Request, ObjectOverrides) {
  const Request r = parse_ok(R"({"objects": [
    {"name": "a", "polygon_mode": "point", "shading": "flat"}, {"name": "b"}]})");
  EXPECT_EQ(r.scene.objects[0].polygon_mode, PolygonMode::point);
  EXPECT_EQ(r.scene.objects[0].shading, Shading::flat);
  EXPECT_FALSE(r.scene.objects[1].polygon_mode.has_value());
  EXPECT_FALSE(r.scene.objects[1].shading.has_value());
}

TEST(Request, Primitives) {
  const Request r = parse_ok(R"({"objects": [
    {"mesh": {"primitive": "sphere", "radius": 2, "slices": 8, "stacks": 4}},
    {"mesh": {"primitive": "cube", "size": 3}},
    {"mesh": {"primitive": "plane", "size": 5, "subdivisions": 7}},
    {"mesh": {"primitive": "torus", "major_radius": 2, "minor_radius": 0.5, "slices": 9,
              "stacks": 5}},
    {"mesh": {"radius": 4}},
    {"mesh": {"primitive": "cube"}}]})");
  const auto& o = r.scene.objects;
  ASSERT_EQ(o.size(), 6u);
  const auto& sphere = std::get<SphereMesh>(o[0].mesh);
  EXPECT_EQ(sphere.radius, 2.0);
  EXPECT_EQ(sphere.slices, 8);
  EXPECT_EQ(sphere.stacks, 4);
  EXPECT_EQ(std::get<CubeMesh>(o[1].mesh).size, 3.0);
  const auto& plane = std::get<PlaneMesh>(o[2].mesh);
  EXPECT_EQ(plane.size, 5.0);
  EXPECT_EQ(plane.subdivisions, 7);
  const auto& torus = std::get<TorusMesh>(o[3].mesh);
  EXPECT_EQ(torus.major_radius, 2.0);
  EXPECT_EQ(torus.minor_radius, 0.5);
  EXPECT_EQ(torus.slices, 9);
  EXPECT_EQ(torus.stacks, 5);
  EXPECT_EQ(std::get<SphereMesh>(o[4].mesh).radius, 4.0);  // "primitive" defaults to sphere
  EXPECT_EQ(std::get<CubeMesh>(o[5].mesh).size, 1.0);
}

TEST(Request, InlineMesh) {
  const Request r = parse_ok(R"({"objects": [
    {"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0], "normals": [0, 0, 1, 0, 0, 1,
              0, 0, 1, 0, 0, 1], "indices": [0, 1, 2, 2, 1, 3.0]}},
    {"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0]}}]})");
  const auto& a = std::get<InlineMesh>(r.scene.objects[0].mesh);
  EXPECT_EQ(a.positions.size(), 12u);
  EXPECT_EQ(a.normals.size(), 12u);
  EXPECT_EQ(a.indices, (std::vector<std::uint32_t>{0, 1, 2, 2, 1, 3}));
  const auto& b = std::get<InlineMesh>(r.scene.objects[1].mesh);
  EXPECT_TRUE(b.normals.empty());
  EXPECT_TRUE(b.indices.empty());
  EXPECT_EQ(triangle_count(b), 1u);
}

TEST(Request, TransformComposes) {
  const Request r = parse_ok(R"({"objects": [{"transform": {"translate": [1, 2, 3],
    "rotate": {"axis": [0, 0, 2], "deg": 90}, "scale": [2, 2, 2]}}]})");
  const glm::dmat4 expected =
      compose_transform(glm::dvec3(1, 2, 3), glm::dvec3(0, 0, 2), 90.0, glm::dvec3(2.0));
  EXPECT_EQ(r.scene.objects[0].model, expected);
  // Scale first, then rotate, then translate: +x goes to 2 * +y, plus (1, 2, 3).
  const glm::dvec4 p = r.scene.objects[0].model * glm::dvec4(1, 0, 0, 1);
  EXPECT_NEAR(p.x, 1.0, 1e-12);
  EXPECT_NEAR(p.y, 4.0, 1e-12);
  EXPECT_NEAR(p.z, 3.0, 1e-12);
}

TEST(Request, TransformMatrixIsColumnMajor) {
  const Request r = parse_ok(R"({"objects": [{"transform": {"matrix":
    [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  5, 6, 7, 1]}}]})");
  const glm::dmat4& m = r.scene.objects[0].model;
  EXPECT_EQ(m[3], glm::dvec4(5, 6, 7, 1));  // the fourth column: translation
  EXPECT_EQ(m[0], glm::dvec4(1, 0, 0, 0));
}

// ---- unknown fields and did-you-mean ---------------------------------------------------

TEST(Request, TypoGetsDidYouMean) {
  const Error e = parse_fail(R"({"materials": {"red": {"shineness": 32}}})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/materials/red/shineness");
  EXPECT_EQ(e.message,
            "unknown field \"shineness\" at /materials/red; did you mean \"shininess\"?");
}

TEST(Request, UnknownFieldWithoutHintListsTheKnownOnes) {
  const Error e = parse_fail(R"({"frobnicate": 1})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/frobnicate");
  EXPECT_TRUE(
      e.message.starts_with("unknown field \"frobnicate\" at the top level; known fields: id, op,"))
      << e.message;
}

TEST(Request, UnknownFieldsAtEveryLevel) {
  EXPECT_INVALID(R"({"widht": 5})", "/widht");
  EXPECT_INVALID(R"({"camera": {"fovy": 5}})", "/camera/fovy");
  EXPECT_INVALID(R"({"lights": [{"postion": [0, 0, 1, 0]}]})", "/lights/0/postion");
  EXPECT_INVALID(R"({"lights": [{"spot": {"cutoff": 5}}]})", "/lights/0/spot/cutoff");
  EXPECT_INVALID(R"({"objects": [{"nmae": "x"}]})", "/objects/0/nmae");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"primitive": "cube", "radius": 1}}]})",
                 "/objects/0/mesh/radius");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": [0, 0, 0], "uvs": []}}]})",
                 "/objects/0/mesh/uvs");
  EXPECT_INVALID(R"({"objects": [{"transform": {"translation": [0, 0, 0]}}]})",
                 "/objects/0/transform/translation");
  EXPECT_INVALID(R"({"objects": [{"transform": {"rotate": {"angle": 3}}}]})",
                 "/objects/0/transform/rotate/angle");
  EXPECT_INVALID(R"({"output": {"level": 3}})", "/output/level");
}

TEST(Request, HugeUnknownKeyIsCutInTheMessage) {
  const std::string key(1'000'000, 'k');
  const Error e = parse_fail("{\"" + key + "\": 1}");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/" + key);
  EXPECT_LT(e.message.size(), 1000u);
}

TEST(Request, DidYouMeanOnTransposition) {
  const Error e = parse_fail(R"({"camera": {"fov_y_dge": 30}})");
  EXPECT_NE(e.message.find("did you mean \"fov_y_deg\"?"), std::string::npos) << e.message;
}

TEST(Request, PointerEscapesMaterialNames) {
  EXPECT_INVALID(R"({"materials": {"a/b": {"x": 1}}})", "/materials/a~1b/x");
  EXPECT_INVALID(R"({"materials": {"a~b": {"shininess": -1}}})", "/materials/a~0b/shininess");
}

// ---- enumerations ----------------------------------------------------------------------

TEST(Request, EnumTyposGetDidYouMean) {
  const Error e = parse_fail(R"({"shading": "phonng"})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/shading");
  EXPECT_EQ(e.message,
            "unknown shading \"phonng\" at /shading (expected \"phong\", \"gouraud\" or "
            "\"flat\"); did you mean \"phong\"?");
  EXPECT_INVALID(R"({"reflection": "blinn_phong"})", "/reflection");
  EXPECT_NE(parse_fail(R"({"reflection": "blinn_phong"})").message.find("\"blinn-phong\"?"),
            std::string::npos);
  EXPECT_INVALID(R"({"polygon_mode": "lines"})", "/polygon_mode");
  EXPECT_INVALID(R"({"camera": {"projection": "ortho"}})", "/camera/projection");
  EXPECT_INVALID(R"({"op": "rendr"})", "/op");
  EXPECT_INVALID(R"({"op": "comapre"})", "/op");
  EXPECT_INVALID(R"({"objects": [{"shading": "smooth"}]})", "/objects/0/shading");
  EXPECT_INVALID(R"({"objects": [{"polygon_mode": "wire"}]})", "/objects/0/polygon_mode");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"primitive": "cylinder"}}]})",
                 "/objects/0/mesh/primitive");
  EXPECT_INVALID(R"({"output": {"format": "jpeg"}})", "/output/format");
  EXPECT_INVALID(R"({"output": {"filter": "sub"}})", "/output/filter");
  EXPECT_INVALID(R"({"output": {"encoding": "hex"}})", "/output/encoding");
  EXPECT_INVALID(R"({"backend": "gpu"})", "/backend");
  EXPECT_INVALID(R"({"shading": 1})", "/shading");
}

// ---- types, lengths, finiteness, integers ----------------------------------------------

TEST(Request, WrongTypes) {
  const Error e = parse_fail(R"({"camera": {"near": "0.1"}})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/camera/near");
  EXPECT_EQ(e.message, "expected a number at /camera/near, got a string");
  EXPECT_INVALID("[]", "");
  EXPECT_INVALID(R"({"camera": []})", "/camera");
  EXPECT_INVALID(R"({"width": true})", "/width");
  EXPECT_INVALID(R"({"lights": {}})", "/lights");
  EXPECT_INVALID(R"({"lights": [5]})", "/lights/0");
  EXPECT_INVALID(R"({"materials": []})", "/materials");
  EXPECT_INVALID(R"({"objects": [{"name": 5}]})", "/objects/0/name");
  EXPECT_INVALID(R"({"objects": [{"mesh": "sphere"}]})", "/objects/0/mesh");
  EXPECT_INVALID(R"({"lights": [{"position": [0, 0, "1", 1]}]})", "/lights/0/position/2");
  EXPECT_INVALID(R"({"blobs": 3})", "/blobs");
}

TEST(Request, ArrayLengths) {
  const Error e = parse_fail(R"({"camera": {"eye": [0, 3]}})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/camera/eye");
  EXPECT_EQ(e.message, "expected an array of 3 numbers at /camera/eye, got 2");
  EXPECT_INVALID(R"({"lights": [{"position": [1, 1, 1]}]})", "/lights/0/position");
  EXPECT_INVALID(R"({"background": [0, 0]})", "/background");
  EXPECT_INVALID(R"({"background": [0, 0, 0, 1, 1]})", "/background");
  EXPECT_INVALID(R"({"materials": {"m": {"diffuse": [1, 1, 1, 1, 1]}}})", "/materials/m/diffuse");
  EXPECT_INVALID(R"({"materials": {"m": {"ambient": [1, 1, 1, 1]}}})", "/materials/m/ambient");
  EXPECT_INVALID(R"({"objects": [{"transform": {"matrix": [1, 0, 0]}}]})",
                 "/objects/0/transform/matrix");
}

TEST(Request, NumbersMustBeFinite) {
  json j = json::parse(R"({"camera": {"near": 0.1}, "lights": [{"position": [0, 0, 1, 1]}]})");
  j["camera"]["near"] = std::nan("");
  auto r = parse_request(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(r.error().path, "/camera/near");

  j = json::parse(R"({"lights": [{"position": [0, 0, 1, 1]}]})");
  j["lights"][0]["position"][1] = INFINITY;
  r = parse_request(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/lights/0/position/1");
}

TEST(Request, OverflowingNumberInRequestText) {
  const Error e = parse_fail(R"({"lights": [{"position": [0, 1e400, 0, 1]}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/lights/0/position/1");
}

TEST(Request, IntegersWhereIntegersAreExpected) {
  EXPECT_EQ(parse_ok(R"({"width": 64.0})").scene.width, 64);
  const Error e = parse_fail(R"({"width": 64.5})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/width");
  EXPECT_EQ(e.message, "expected an integer at /width, got 64.5");
  EXPECT_INVALID(R"({"height": 1e-3})", "/height");
  EXPECT_INVALID(R"({"msaa": 4.5})", "/msaa");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"slices": 8.5}}]})", "/objects/0/mesh/slices");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"primitive": "plane", "subdivisions": 2.5}}]})",
                 "/objects/0/mesh/subdivisions");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                           "indices": [0, 1, 1.5]}}]})",
                 "/objects/0/mesh/indices/2");
  EXPECT_INVALID(R"({"output": {"compression": 1.5}})", "/output/compression");
  EXPECT_INVALID(R"({"blobs": [1, 2.5]})", "/blobs/1");
}

// ---- value ranges ----------------------------------------------------------------------

TEST(Request, ColoursAreNonNegative) {
  const Error e = parse_fail(R"({"materials": {"m": {"ambient": [0.1, -0.5, 0]}}})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/materials/m/ambient/1");
  EXPECT_EQ(e.message, "/materials/m/ambient/1 must be non-negative, got -0.5");
  EXPECT_INVALID(R"({"materials": {"m": {"diffuse": [0, 0, -1, 1]}}})", "/materials/m/diffuse/2");
  EXPECT_INVALID(R"({"materials": {"m": {"specular": [-1, 0, 0]}}})", "/materials/m/specular/0");
  EXPECT_INVALID(R"({"materials": {"m": {"emission": [0, -1, 0]}}})", "/materials/m/emission/1");
  EXPECT_INVALID(R"({"lights": [{"ambient": [-1, 0, 0]}]})", "/lights/0/ambient/0");
  EXPECT_INVALID(R"({"lights": [{"diffuse": [0, 0, -1]}]})", "/lights/0/diffuse/2");
  EXPECT_INVALID(R"({"lights": [{"specular": [0, -1, 0]}]})", "/lights/0/specular/1");
  EXPECT_INVALID(R"({"global_ambient": [-0.1, 0, 0]})", "/global_ambient/0");
  EXPECT_INVALID(R"({"background": [0, 0, -1]})", "/background/2");
}

TEST(Request, AlphaIsInZeroOne) {
  EXPECT_INVALID(R"({"materials": {"m": {"diffuse": [0, 0, 0, 1.5]}}})", "/materials/m/diffuse/3");
  EXPECT_INVALID(R"({"background": [0, 0, 0, 2]})", "/background/3");
  EXPECT_EQ(parse_ok(R"({"background": [0, 0, 0, 0]})").scene.background.a, 0.0);
}

TEST(Request, Shininess) {
  EXPECT_INVALID(R"({"materials": {"m": {"shininess": -1}}})", "/materials/m/shininess");
  EXPECT_EQ(parse_ok(R"({"materials": {"m": {"shininess": 0}}})").scene.materials.at("m").shininess,
            0.0);
}

TEST(Request, Attenuation) {
  EXPECT_INVALID(R"({"lights": [{"attenuation": [1, -0.1, 0]}]})", "/lights/0/attenuation/1");
  const Error e = parse_fail(R"({"lights": [{"attenuation": [0, 0, 0]}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/lights/0/attenuation");
  EXPECT_NE(e.message.find("must not be all zero"), std::string::npos) << e.message;
}

TEST(Request, ParallelLightNeedsADirection) {
  EXPECT_INVALID(R"({"lights": [{"position": [0, 0, 0, 0]}]})", "/lights/0/position");
}

TEST(Request, Spot) {
  EXPECT_INVALID(R"({"lights": [{"spot": {"cutoff_deg": 90.5}}]})", "/lights/0/spot/cutoff_deg");
  EXPECT_INVALID(R"({"lights": [{"spot": {"cutoff_deg": -1}}]})", "/lights/0/spot/cutoff_deg");
  EXPECT_INVALID(R"({"lights": [{"spot": {"exponent": -1}}]})", "/lights/0/spot/exponent");
  EXPECT_INVALID(R"({"lights": [{"spot": {"direction": [0, 0, 0]}}]})", "/lights/0/spot/direction");
  const Error e = parse_fail(R"({"lights": [{}, {"position": [1, 0, 0, 0], "spot": {}}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/lights/1/spot");
  EXPECT_TRUE(parse_ok(R"({"lights": [{"spot": {"cutoff_deg": 0}}]})").scene.lights[0].spot);
}

TEST(Request, CameraRanges) {
  EXPECT_INVALID(R"({"camera": {"near": 0}})", "/camera/near");
  EXPECT_INVALID(R"({"camera": {"near": -1}})", "/camera/near");
  EXPECT_INVALID(R"({"camera": {"near": 1, "far": 1}})", "/camera/far");
  EXPECT_INVALID(R"({"camera": {"near": 200}})", "/camera/far");
  EXPECT_INVALID(R"({"camera": {"fov_y_deg": 0}})", "/camera/fov_y_deg");
  EXPECT_INVALID(R"({"camera": {"fov_y_deg": 180}})", "/camera/fov_y_deg");
  EXPECT_INVALID(R"({"camera": {"ortho_height": 0}})", "/camera/ortho_height");
  EXPECT_INVALID(R"({"camera": {"eye": [1, 2, 3], "target": [1, 2, 3]}})", "/camera/target");
  EXPECT_INVALID(R"({"camera": {"eye": [0, 3, 0], "up": [0, 1, 0]}})", "/camera/up");
  EXPECT_INVALID(R"({"camera": {"up": [0, 0, -2]}})", "/camera/up");
  EXPECT_INVALID(R"({"camera": {"up": [0, 0, 0]}})", "/camera/up");
}

TEST(Request, LineWidthAndPointSize) {
  EXPECT_INVALID(R"({"line_width": 0})", "/line_width");
  EXPECT_INVALID(R"({"point_size": -2})", "/point_size");
}

TEST(Request, WidthAndHeight) {
  EXPECT_INVALID(R"({"width": 0})", "/width");
  EXPECT_INVALID(R"({"height": -5})", "/height");
  const Error e = parse_fail(R"({"width": 10000})");
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/width");
  EXPECT_EQ(e.message, "/width is 10000, over the limit of 8192 (the server's --max-width)");
  RequestLimits limits;
  limits.max_height = 100;
  EXPECT_TRUE(parse(R"({"height": 100})", limits).ok());
  const Error h = parse_fail(R"({"height": 101})", limits);
  EXPECT_EQ(h.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(h.path, "/height");
  EXPECT_NE(h.message.find("--max-height"), std::string::npos) << h.message;
  EXPECT_NE(h.message.find("100"), std::string::npos) << h.message;
  // Far past int: still a clean limit error.
  EXPECT_REJECTED(R"({"width": 1e30})", ErrorCode::limit_exceeded, "/width");
  EXPECT_REJECTED(R"({"width": 99999999999999999999})", ErrorCode::limit_exceeded, "/width");
}

TEST(Request, Msaa) {
  EXPECT_EQ(parse_ok(R"({"msaa": 16})").scene.msaa, 16);
  EXPECT_INVALID(R"({"msaa": 3})", "/msaa");
  EXPECT_INVALID(R"({"msaa": 32})", "/msaa");
  EXPECT_INVALID(R"({"msaa": 0})", "/msaa");
  RequestLimits limits;
  limits.max_msaa = 4;
  const Error e = parse_fail(R"({"msaa": 8})", limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/msaa");
  EXPECT_NE(e.message.find("--max-msaa"), std::string::npos) << e.message;
}

TEST(Request, TriangleLimit) {
  RequestLimits limits;
  limits.max_triangles = triangle_count(SphereMesh{});  // exactly the default scene
  EXPECT_TRUE(parse("{}", limits).ok());
  const Error e = parse_fail(R"({"objects": [{}, {"mesh": {"primitive": "cube"}}]})", limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/objects");
  const std::string total = std::to_string(limits.max_triangles + 12) + " triangles";
  EXPECT_NE(e.message.find(total), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("--max-triangles"), std::string::npos) << e.message;
  const std::string s2 = read_canonical_scene("s2.json");
  ASSERT_FALSE(s2.empty()) << "bench/scenes/s2.json cannot be read";
  limits.max_triangles = 100'000;
  EXPECT_EQ(parse_fail(s2, limits).code, ErrorCode::limit_exceeded);
  // A sphere at the tessellation maximum is counted, not overflowed.
  const Error huge =
      parse_fail(R"({"objects": [{"mesh": {"slices": 1048576, "stacks": 1048576}}]})");
  EXPECT_EQ(huge.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(huge.path, "/objects");
  // info and ping draw nothing, so the default scene's triangles do not count for them.
  limits.max_triangles = 5;
  EXPECT_TRUE(parse(R"({"op": "info"})", limits).ok());
  EXPECT_TRUE(parse(R"({"op": "ping"})", limits).ok());
  EXPECT_EQ(parse_fail(R"({"op": "render"})", limits).code, ErrorCode::limit_exceeded);
}

TEST(Request, LightAndObjectLimits) {
  RequestLimits limits;
  limits.max_lights = 2;
  limits.max_objects = 1;
  EXPECT_TRUE(parse(R"({"lights": [{}, {}]})", limits).ok());
  const Error l = parse_fail(R"({"lights": [{}, {}, {}]})", limits);
  EXPECT_EQ(l.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(l.path, "/lights");
  EXPECT_NE(l.message.find("--max-lights"), std::string::npos) << l.message;
  const Error o = parse_fail(R"({"objects": [{}, {}]})", limits);
  EXPECT_EQ(o.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(o.path, "/objects");
  EXPECT_NE(o.message.find("--max-objects"), std::string::npos) << o.message;
}

TEST(Request, Tessellation) {
  EXPECT_INVALID(R"({"objects": [{"mesh": {"slices": 2}}]})", "/objects/0/mesh/slices");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"stacks": 1}}]})", "/objects/0/mesh/stacks");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"radius": 0}}]})", "/objects/0/mesh/radius");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"slices": 2000000}}]})", "/objects/0/mesh/slices");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"primitive": "cube", "size": -1}}]})",
                 "/objects/0/mesh/size");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"primitive": "plane", "subdivisions": 0}}]})",
                 "/objects/0/mesh/subdivisions");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"primitive": "torus", "minor_radius": 0}}]})",
                 "/objects/0/mesh/minor_radius");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"primitive": "torus", "stacks": 2}}]})",
                 "/objects/0/mesh/stacks");
}

TEST(Request, InlineMeshChecks) {
  EXPECT_INVALID(R"({"objects": [{"mesh": {"indices": [0, 1, 2]}}]})", "/objects/0/mesh/positions");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1]}}]})",
                 "/objects/0/mesh/positions");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": []}}]})", "/objects/0/mesh/positions");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0]}}]})",
                 "/objects/0/mesh/positions");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                           "normals": [0, 0, 1]}}]})",
                 "/objects/0/mesh/normals");
  const Error e = parse_fail(R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                                       "indices": [0, 1, 3]}}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/objects/0/mesh/indices/2");
  EXPECT_EQ(e.message, "/objects/0/mesh/indices/2 is 3, but the mesh has 3 vertices");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                           "indices": [0, -1, 2]}}]})",
                 "/objects/0/mesh/indices/1");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                           "indices": [0, 1]}}]})",
                 "/objects/0/mesh/indices");
  EXPECT_INVALID(R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, "x", 0, 1, 0]}}]})",
                 "/objects/0/mesh/positions/5");
}

TEST(Request, GltfBlobMustBeAttached) {
  // glTF itself is tested in request_gltf_test.cpp; here: no blobs, so blob 0 is missing.
  const Error e = parse_fail(R"({"objects": [{"mesh": {"gltf": {"blob": 0}}}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/objects/0/mesh/gltf/blob");
}

TEST(Request, TransformChecks) {
  const Error e = parse_fail(R"({"objects": [{"transform": {"translate": [1, 0, 0],
    "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/objects/0/transform/matrix");
  EXPECT_NE(e.message.find("both \"matrix\" and \"translate\""), std::string::npos) << e.message;
  // Flattened objects are valid scenes: their normals come from the cofactor matrix.
  EXPECT_TRUE(parse_request(nlohmann::json::parse(R"({"objects": [{"transform": {"matrix":
    [1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}}]})")));
  EXPECT_TRUE(parse_request(
      nlohmann::json::parse(R"({"objects": [{"transform": {"scale": [1, 0, 1]}}]})")));
  EXPECT_INVALID(R"({"objects": [{"transform": {"rotate": {"axis": [0, 0, 0], "deg": 5}}}]})",
                 "/objects/0/transform/rotate/axis");
  EXPECT_INVALID(R"({"objects": [{"transform": {"rotate": {"deg": "5"}}}]})",
                 "/objects/0/transform/rotate/deg");
}

// ---- references ------------------------------------------------------------------------

TEST(Request, UnknownMaterialListsTheKnownOnes) {
  const Error e = parse_fail(
      R"({"materials": {"red": {}, "blue": {}}, "objects": [{"name": "a", "material": "rde"}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/objects/0/material");
  EXPECT_EQ(e.message,
            "unknown material \"rde\" at /objects/0/material; known materials: \"default\", "
            "\"blue\" or \"red\"; did you mean \"red\"?");
}

TEST(Request, DuplicateObjectNames) {
  const Error e = parse_fail(R"({"objects": [{"name": "a"}, {"name": "b"}, {"name": "a"}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/objects/2/name");
  EXPECT_NE(e.message.find("already used by /objects/0"), std::string::npos) << e.message;
  EXPECT_INVALID(R"({"objects": [{"name": ""}]})", "/objects/0/name");
  // Unnamed objects do not clash.
  EXPECT_TRUE(parse(R"({"objects": [{}, {}]})").ok());
}

TEST(Request, LightSpace) {
  const Error e =
      parse_fail(R"({"objects": [{"name": "ball"}], "lights": [{"space": "object:bal"}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/lights/0/space");
  EXPECT_NE(e.message.find("did you mean \"object:ball\"?"), std::string::npos) << e.message;
  EXPECT_INVALID(R"({"lights": [{"space": "wrld"}]})", "/lights/0/space");
  EXPECT_NE(parse_fail(R"({"lights": [{"space": "wrld"}]})").message.find("\"world\"?"),
            std::string::npos);
  EXPECT_INVALID(R"({"lights": [{"space": "object:"}]})", "/lights/0/space");
  EXPECT_INVALID(R"({"objects": [{}], "lights": [{"space": "object:ball"}]})", "/lights/0/space");
  EXPECT_INVALID(R"({"lights": [{"space": 1}]})", "/lights/0/space");
}

TEST(Request, Blobs) {
  EXPECT_TRUE(parse(R"({"blobs": []})").ok());
  EXPECT_INVALID(R"({"blobs": [1, -1]})", "/blobs/1");
  EXPECT_INVALID(R"({"blobs": ["1"]})", "/blobs/0");
}

TEST(Request, OutputRanges) {
  EXPECT_EQ(parse_ok(R"({"output": {"compression": 0}})").output.compression, 0);
  EXPECT_INVALID(R"({"output": {"compression": 13}})", "/output/compression");
  EXPECT_INVALID(R"({"output": {"compression": -1}})", "/output/compression");
  EXPECT_INVALID(R"({"output": []})", "/output");
  EXPECT_EQ(parse_ok(R"({"output": {"compression": 1}})").output.compression, 1);
  EXPECT_EQ(parse_ok(R"({"output": {"compression": "fast"}})").output.compression, kPngFast);
  // The filter is the level's own (automatic: the fast level's per-row choice, up at a
  // libdeflate level) unless the request names one.
  EXPECT_EQ(parse_ok(R"({"output": {"compression": "fast"}})").output.filter, PngFilter::automatic);
  EXPECT_EQ(parse_ok(R"({"output": {"compression": "fast", "filter": "up"}})").output.filter,
            PngFilter::up);
  EXPECT_EQ(parse_ok(R"({"output": {"compression": 1}})").output.filter, PngFilter::automatic);
  const Error e = parse_fail(R"({"output": {"compression": "fastest"}})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/output/compression");
  EXPECT_NE(e.message.find("\"fast\""), std::string::npos) << e.message;
}

TEST(Request, EmptyMaterialName) {
  EXPECT_INVALID(R"({"materials": {"": {}}})", "/materials/");
}

}  // namespace
}  // namespace shadepipe::server
