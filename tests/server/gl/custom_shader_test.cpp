// GL tier: caller-supplied shaders. Every GLSL version from 110 (and none at all) to 460,
// core and compatibility, compiles and draws on the profile chosen for it; compile and link
// failures come back with the student's own line numbers; request uniforms of every kind
// reach the program and mismatches are errors naming the uniform; the lecture's and the
// modern interface reproduce the built-in Phong model, and so do shaders written in Angel's
// and LearnOpenGL's conventions (tests/fixtures/shaders/), through interfaces the reply
// names; near misses, unfed attributes, unmapped names and a missing #version line get
// hints with exact wording.
#include <gtest/gtest.h>

#include <shadepipe/compare.hpp>
#include <shadepipe/shader_diagnostics.hpp>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "gl_fixture.hpp"
#include "protocol/request.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {
namespace {

using nlohmann::json;

std::unique_ptr<RenderService> make_service() {
  ContextOptions options;
  options.backend = Backend::egl_surfaceless;
  auto service = RenderService::create(options);
  if (!service) {
    if (shadepipe::testing::require_gl()) ADD_FAILURE() << service.error().message;
    return nullptr;
  }
  return std::move(service.value());
}

#define SERVICE_OR_SKIP(var)                                                \
  auto var = make_service();                                                \
  if (!var) {                                                               \
    if (!shadepipe::testing::require_gl()) GTEST_SKIP() << "no GL context"; \
    return;                                                                 \
  }

Request parse(const json& j) {
  auto r = parse_request(j);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r.value()) : Request{};
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  EXPECT_TRUE(in.good() || in.eof()) << path;
  return s.str();
}

Image decode(const std::vector<std::uint8_t>& png) {
  auto image = decode_png(png);
  EXPECT_TRUE(image.ok());
  return image.ok() ? image.value() : Image{};
}

// ---- versions and profiles -------------------------------------------------------------

struct VersionCase {
  const char* name;
  const char* vertex;
  const char* fragment;
  const char* profile;
};

constexpr const char* kLegacyVertex = R"(
attribute vec4 aPosition;
uniform mat4 uModelViewProjection;
void main() { gl_Position = uModelViewProjection * aPosition; }
)";
constexpr const char* kLegacyFragment = R"(
uniform vec3 uColor;
void main() { gl_FragColor = vec4(uColor, 1.0); }
)";
constexpr const char* kModernVertex = R"(
in vec4 aPosition;
uniform mat4 uModelViewProjection;
void main() { gl_Position = uModelViewProjection * aPosition; }
)";
constexpr const char* kModernFragment = R"(
uniform vec3 uColor;
out vec4 color;
void main() { color = vec4(uColor, 1.0); }
)";

std::vector<VersionCase> version_cases() {
  static const std::string legacy_v = kLegacyVertex, legacy_f = kLegacyFragment;
  static const std::string modern_v = kModernVertex, modern_f = kModernFragment;
  static std::vector<std::string> storage;
  std::vector<VersionCase> out;
  const auto add = [&](const char* name, const std::string& header, const std::string& v,
                       const std::string& f, const char* profile) {
    storage.push_back(header + v);
    const char* vs = storage.back().c_str();
    storage.push_back(header + f);
    out.push_back({name, vs, storage.back().c_str(), profile});
  };
  storage.reserve(64);
  add("none", "", legacy_v, legacy_f, "compatibility");
  add("110", "#version 110\n", legacy_v, legacy_f, "compatibility");
  add("120", "#version 120\n", legacy_v, legacy_f, "compatibility");
  add("130", "#version 130\n", modern_v, modern_f, "compatibility");
  add("140", "#version 140\n", modern_v, modern_f, "core");
  add("150", "#version 150\n", modern_v, modern_f, "core");
  add("150_compatibility", "#version 150 compatibility\n", modern_v, legacy_f, "compatibility");
  for (const char* v : {"330", "400", "410", "420", "430", "440", "450", "460"}) {
    add(v, std::string("#version ") + v + " core\n", modern_v, modern_f, "core");
  }
  add("460_compatibility", "#version 460 compatibility\n", legacy_v, legacy_f, "compatibility");
  add("300_es", "#version 300 es\nprecision highp float;\n", modern_v, modern_f, "core");
  return out;
}

TEST(CustomShaders, EveryVersionCompilesAndDraws) {
  SERVICE_OR_SKIP(service);
  for (const VersionCase& c : version_cases()) {
    SCOPED_TRACE(c.name);
    Request r = parse({{"width", 32},
                       {"height", 32},
                       {"shaders",
                        {{"vertex", c.vertex},
                         {"fragment", c.fragment},
                         {"uniforms", {{"uColor", {0.2, 0.4, 0.6}}}}}}});
    auto result = service->render(r);
    ASSERT_TRUE(result.ok()) << result.error().message;
    EXPECT_EQ(result->profile, c.profile);
    const Image image = decode(result->png);
    const std::uint8_t* centre = image.pixel(16, 16);
    EXPECT_EQ(centre[0], 51);
    EXPECT_EQ(centre[1], 102);
    EXPECT_EQ(centre[2], 153);
    const std::uint8_t* corner = image.pixel(0, 0);
    EXPECT_EQ(corner[0], 0);  // the background around the sphere
  }
}

// ---- failures ---------------------------------------------------------------------------

/// The error of rendering a fragment source that must not compile, with a good vertex stage.
Error fragment_failure(RenderService& service, const std::string& fragment) {
  auto result =
      service.render(parse({{"shaders",
                             {{"vertex", std::string("#version 330 core\n") + kModernVertex},
                              {"fragment", fragment}}}}));
  EXPECT_FALSE(result.ok());
  if (result.ok()) return {};
  EXPECT_EQ(result.error().code, ErrorCode::shader_compile);
  return result.error();
}

TEST(CustomShaders, CompileErrorsComeBackOnTheStudentsLines) {
  SERVICE_OR_SKIP(service);
  const std::string fragment =
      "#version 330 core\n"     // 1
      "uniform vec3 uColor;\n"  // 2
      "out vec4 color;\n"       // 3
      "\n"                      // 4
      "void main() {\n"         // 5
      "  vec3 c = uColr;\n"     // 6: the typo
      "  color = vec4(c, 1.0);\n"
      "}\n";
  const Error e = fragment_failure(*service, fragment);
  EXPECT_EQ(e.path, "/shaders/fragment");
  ASSERT_TRUE(e.shader);
  EXPECT_EQ(e.shader->stage, "fragment");
  ASSERT_FALSE(e.shader->errors.empty());
  EXPECT_EQ(e.shader->errors[0].line, 6);
  EXPECT_GT(e.shader->errors[0].column, 0);
  EXPECT_NE(e.shader->errors[0].message.find("uColr"), std::string::npos);
  EXPECT_NE(e.shader->log.find("uColr"), std::string::npos);
  EXPECT_NE(e.message.find("line 6"), std::string::npos);

  // No #version: a compatibility-profile source; the error is still on its own line 3.
  Request legacy =
      parse({{"shaders",
              {{"vertex", kLegacyVertex},
               {"fragment",
                "uniform vec3 uColor;\nvoid main() {\n  gl_FragColor = vec4(uColor, 1.0)\n}\n"}}}});
  auto legacy_result = service->render(legacy);
  ASSERT_FALSE(legacy_result.ok());
  ASSERT_TRUE(legacy_result.error().shader);
  EXPECT_EQ(legacy_result.error().shader->errors.at(0).line, 4);  // the parser sees "}" on 4

  // The service is fine afterwards.
  EXPECT_TRUE(service->render(parse({{"width", 16}, {"height", 16}})).ok());
}

TEST(CustomShaders, LinkErrorsNameTheLinkStage) {
  SERVICE_OR_SKIP(service);
  // One uniform declared with two types in the two stages compiles, but cannot link.
  Request r = parse({{"shaders",
                      {{"vertex",
                        "#version 330 core\nin vec4 aPosition;\nuniform float uScale;\n"
                        "void main() { gl_Position = aPosition * uScale; }\n"},
                       {"fragment",
                        "#version 330 core\nuniform vec3 uScale;\nout vec4 c;\nvoid main() { c = "
                        "vec4(uScale, 1.0); }\n"}}}});
  auto result = service->render(r);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code, ErrorCode::shader_compile);
  EXPECT_EQ(result.error().path, "/shaders");
  ASSERT_TRUE(result.error().shader);
  EXPECT_EQ(result.error().shader->stage, "link");
  EXPECT_NE(result.error().shader->log.find("uScale"), std::string::npos);
}

// ---- uniforms ---------------------------------------------------------------------------

constexpr const char* kUniformProbe = R"(#version 330 core
struct S { float a; vec2 b; };
uniform float uF;
uniform int uI;
uniform uint uU;
uniform bool uB;
uniform vec3 uV;
uniform ivec2 uIV;
uniform mat2 uM2;
uniform mat3 uM3;
uniform float uArr[3];
uniform S uS;
uniform S uSArr[2];
uniform float uK = 0.75;
out vec4 color;
void main() {
  bool ok = uF == 0.25 && uI == -3 && uU == 7u && uB && uV == vec3(1.0, 2.0, 3.0) &&
            uIV == ivec2(4, 5) && uM2 == mat2(1.0, 2.0, 3.0, 4.0) && uM3[2][1] == 8.0 &&
            uArr[0] == 1.0 && uArr[1] == 20.0 && uArr[2] == 3.0 && uS.a == 7.0 &&
            uS.b == vec2(8.0, 9.0) && uSArr[0].a == 10.0 && uSArr[1].a == 11.0 &&
            uSArr[0].b == vec2(0.0, 12.0) && uSArr[1].b == vec2(0.0);
  color = vec4(ok ? 0.0 : 1.0, ok ? 1.0 : 0.0, uK, 1.0);
}
)";

json probe_uniforms() {
  return {{"uF", 0.25},
          {"uI", -3},
          {"uU", 7},
          {"uB", true},
          {"uV", {1, 2, 3}},
          {"uIV", {4, 5}},
          {"uM2", {{1, 2}, {3, 4}}},
          {"uM3", {0, 0, 0, 0, 0, 0, 0, 8, 0}},
          {"uArr", {1, 2, 3}},
          {"uArr[1]", 20},
          {"uS", {{"a", 7}, {"b", {8, 9}}}},
          {"uSArr", json::array({{{"a", 10}, {"b", {0, 12}}}, {{"a", 11}, {"b", {0, 0}}}})}};
}

TEST(CustomShaders, RequestUniformsOfEveryKind) {
  SERVICE_OR_SKIP(service);
  json j = {{"width", 16},
            {"height", 16},
            {"background", {0, 0, 0, 1}},
            {"objects",
             {{{"mesh", {{"primitive", "plane"}, {"size", 100}}},
               {"transform", {{"rotate", {{"axis", {1, 0, 0}}, {"deg", 90}}}}}}}},
            {"shaders",
             {{"vertex", std::string("#version 330 core\n") + kModernVertex},
              {"fragment", kUniformProbe},
              {"uniforms", probe_uniforms()}}}};
  auto result = service->render(parse(j));
  ASSERT_TRUE(result.ok()) << result.error().message;
  Image image = decode(result->png);
  EXPECT_EQ(image.pixel(8, 8)[0], 0) << "a uniform did not arrive with its value";
  EXPECT_EQ(image.pixel(8, 8)[1], 255);
  EXPECT_EQ(image.pixel(8, 8)[2], 191);  // uK's initialiser, 0.75
  // uK keeps its initialiser, which is worth a warning (nothing set it); nothing else is.
  ASSERT_EQ(result->warnings.size(), 1u);
  EXPECT_NE(result->warnings[0].find("\"uK\" (float) is declared but nothing sets it"),
            std::string::npos)
      << result->warnings[0];

  // A value set once does not leak into the next request that leaves it alone.
  j["shaders"]["uniforms"]["uK"] = 0.25;
  result = service->render(parse(j));
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(decode(result->png).pixel(8, 8)[2], 64);
  j["shaders"]["uniforms"].erase("uK");
  result = service->render(parse(j));
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(decode(result->png).pixel(8, 8)[2], 191);
}

TEST(CustomShaders, UniformMismatchesAreErrorsNamingTheUniform) {
  SERVICE_OR_SKIP(service);
  const auto fails_with = [&](const char* name, json value, const char* needle) {
    json u = probe_uniforms();
    u[name] = std::move(value);
    json j = {{"width", 8},
              {"height", 8},
              {"shaders",
               {{"vertex", std::string("#version 330 core\n") + kModernVertex},
                {"fragment", kUniformProbe},
                {"uniforms", u}}}};
    auto result = service->render(parse(j));
    ASSERT_FALSE(result.ok()) << name;
    EXPECT_EQ(result.error().code, ErrorCode::invalid_request);
    EXPECT_EQ(result.error().path, std::string("/shaders/uniforms/") + name);
    EXPECT_NE(result.error().message.find(std::string("\"") + name + "\""), std::string::npos)
        << result.error().message;
    EXPECT_NE(result.error().message.find(needle), std::string::npos) << result.error().message;
  };
  fails_with("uI", 0.5, "int");
  fails_with("uV", json{1, 2, 3, 4}, "vec3");
  fails_with("uF", true, "booleans");
  fails_with("uU", -1, "unsigned");
  fails_with("uM2", json{1, 2, 3}, "mat2");
}

TEST(CustomShaders, WarningsListWhatNothingSet) {
  SERVICE_OR_SKIP(service);
  json j = {{"width", 8},
            {"height", 8},
            {"shaders",
             {{"vertex", std::string("#version 330 core\n") + kModernVertex},
              {"fragment",
               "#version 330 core\nuniform vec3 uMystery;\nuniform vec3 uColor;\nout vec4 c;\n"
               "void main() { c = vec4(uMystery + uColor, 1.0); }\n"},
              {"uniforms", {{"uColor", {1, 0, 0}}, {"uNotThere", 1}}}}}};
  auto result = service->render(parse(j));
  ASSERT_TRUE(result.ok()) << result.error().message;
  std::string all;
  for (const std::string& w : result->warnings) all += w + "\n";
  EXPECT_NE(all.find("\"uMystery\" (vec3) is declared but nothing sets it"), std::string::npos)
      << all;
  EXPECT_NE(all.find("\"uNotThere\" in the request is not an active uniform"), std::string::npos)
      << all;
  EXPECT_EQ(all.find("uColor"), std::string::npos) << all;
}

TEST(CustomShaders, AttributesCanBeMapped) {
  SERVICE_OR_SKIP(service);
  const std::string vertex =
      "#version 330 core\nin vec3 inPos;\nin vec3 inNormal;\nuniform mat4 uModelViewProjection;\n"
      "out vec3 n;\nvoid main() { n = inNormal; gl_Position = uModelViewProjection * vec4(inPos, "
      "1.0); }\n";
  const std::string fragment =
      "#version 330 core\nin vec3 n;\nout vec4 c;\nvoid main() { c = vec4(normalize(n) * 0.5 + "
      "0.5, 1.0); }\n";
  json j = {
      {"width", 32}, {"height", 32}, {"shaders", {{"vertex", vertex}, {"fragment", fragment}}}};
  auto unmapped = service->render(parse(j));
  ASSERT_TRUE(unmapped.ok()) << unmapped.error().message;
  std::string all;
  for (const std::string& w : unmapped->warnings) all += w + "\n";
  EXPECT_NE(all.find("attribute \"inPos\" is not fed"), std::string::npos) << all;
  j["shaders"]["attributes"] = {{"position", "inPos"}, {"normal", "inNormal"}};
  auto mapped = service->render(parse(j));
  ASSERT_TRUE(mapped.ok()) << mapped.error().message;
  EXPECT_TRUE(mapped->warnings.empty());
  // The sphere's centre faces the camera: normal (0, 0, 1) -> (128, 128, 255).
  const Image image = decode(mapped->png);
  EXPECT_NEAR(image.pixel(16, 16)[0], 128, 3);
  EXPECT_NEAR(image.pixel(16, 16)[2], 255, 1);
}

// ---- the interfaces reproduce the built-in model ----------------------------------------

constexpr const char* kModernPhongVertex = R"(#version 330 core
in vec3 aPosition;
in vec3 aNormal;
uniform mat4 uModelView;
uniform mat4 uProjection;
uniform mat3 uNormalMatrix;
out vec3 vPosition;
out vec3 vNormal;
void main() {
  vec4 eye = uModelView * vec4(aPosition, 1.0);
  vPosition = eye.xyz;
  vNormal = uNormalMatrix * aNormal;
  gl_Position = uProjection * eye;
}
)";
constexpr const char* kModernPhongFragment = R"(#version 330 core
struct Light { vec4 position; vec3 ambient, diffuse, specular, attenuation; };
struct Material { vec3 ambient; vec4 diffuse; vec3 specular; float shininess; vec3 emission; };
uniform Light uLights[4];
uniform int uLightCount;
uniform Material uMaterial;
uniform vec3 uGlobalAmbient;
in vec3 vPosition;
in vec3 vNormal;
out vec4 color;
void main() {
  vec3 N = normalize(vNormal);
  vec3 V = normalize(-vPosition);
  vec3 I = uMaterial.emission + uMaterial.ambient * uGlobalAmbient;
  for (int i = 0; i < uLightCount; ++i) {
    vec3 L = uLights[i].position.xyz;
    float att = 1.0;
    if (uLights[i].position.w != 0.0) {
      L -= vPosition;
      float d = length(L);
      L /= d;
      att = 1.0 / dot(uLights[i].attenuation, vec3(1.0, d, d * d));
    } else {
      L = normalize(L);
    }
    float nl = dot(N, L);
    vec3 c = uMaterial.diffuse.rgb * uLights[i].diffuse * max(nl, 0.0);
    if (nl > 0.0) {
      float nh = max(dot(N, normalize(L + V)), 0.0);
      c += uMaterial.specular * uLights[i].specular *
           (uMaterial.shininess == 0.0 ? 1.0 : pow(nh, uMaterial.shininess));
    }
    I += uMaterial.ambient * uLights[i].ambient + att * c;
  }
  color = vec4(clamp(I, 0.0, 1.0), uMaterial.diffuse.a);
}
)";

json lecture_program(const std::string& name) {
  const std::string dir =
      std::string(SHADEPIPE_SOURCE_DIR) + "/examples/grading/submissions/correct/";
  return {{"vertex", read_text(dir + name + ".vert")},
          {"fragment", read_text(dir + name + ".frag")}};
}

/// Compares the request's shaders against the built-in model of the same scene.
CompareResult against_builtin(RenderService& service, json j) {
  j["op"] = "compare";
  auto outcome = service.compare(parse(j));
  EXPECT_TRUE(outcome.ok()) << (outcome.ok() ? "" : outcome.error().message);
  return outcome.ok() ? outcome->metrics : CompareResult{};
}

TEST(CustomShaders, LectureInterfaceReproducesTheBuiltInPhong) {
  SERVICE_OR_SKIP(service);
  // Moved, rotated and scaled, so that uscale / urotate / utranslate all matter; the light
  // moves with the camera, so that light_position's world space is exercised.
  const json scenes[] = {
      {{"width", 128}, {"height", 128}},
      {{"width", 128},
       {"height", 128},
       {"camera", {{"eye", {1, 2, 4}}}},
       {"lights",
        {{{"position", {1, 1, 0, 1}}, {"space", "view"}, {"attenuation", {1, 0.1, 0.02}}}}},
       {"objects",
        {{{"mesh", {{"primitive", "torus"}}},
          {"transform",
           {{"translate", {0.2, -0.1, 0}},
            {"rotate", {{"axis", {1, 1, 0}}, {"deg", 35}}},
            {"scale", {1.2, 0.8, 1.0}}}}}}}},
  };
  for (const json& scene : scenes) {
    for (const char* program : {"phong", "gouraud"}) {
      SCOPED_TRACE(std::string(program) + " " + scene.dump());
      json j = scene;
      j["shaders"] = lecture_program(program);
      if (std::string(program) == "gouraud") j["shading"] = "gouraud";
      const CompareResult r = against_builtin(*service, j);
      ASSERT_EQ(r.pixels, 128u * 128u);
      // float vs double model-view composition: at most one level, on a handful of pixels.
      EXPECT_LE(r.max_error, 1.0 / 255.0 + 1e-12);
      EXPECT_LT(r.fail_percent, 0.5);
    }
  }
}

TEST(CustomShaders, ModernInterfaceReproducesTheBuiltInPhong) {
  SERVICE_OR_SKIP(service);
  json j = {{"width", 128},
            {"height", 128},
            {"global_ambient", {0.1, 0.1, 0.1}},
            {"lights",
             {{{"position", {2, 2, 2, 1}}},
              {{"position", {-1, 0, 1, 0}}, {"diffuse", {0.3, 0.3, 0.6}}, {"ambient", {0, 0, 0}}}}},
            {"materials", {{"m", {{"emission", {0.05, 0, 0}}, {"shininess", 12}}}}},
            {"objects", {{{"material", "m"}, {"transform", {{"scale", {1, 0.7, 1}}}}}}},
            {"shaders", {{"vertex", kModernPhongVertex}, {"fragment", kModernPhongFragment}}}};
  const CompareResult r = against_builtin(*service, j);
  EXPECT_LE(r.max_error, 1.0 / 255.0 + 1e-12);
}

TEST(CustomShaders, PerObjectShadersMixWithTheBuiltInModel) {
  SERVICE_OR_SKIP(service);
  json j = {{"width", 64},
            {"height", 32},
            {"camera", {{"eye", {0, 0, 5}}}},
            {"objects",
             {{{"name", "left"}, {"transform", {{"translate", {-1.2, 0, 0}}}}},
              {{"name", "right"},
               {"transform", {{"translate", {1.2, 0, 0}}}},
               {"shaders",
                {{"vertex", std::string("#version 330 core\n") + kModernVertex},
                 {"fragment", std::string("#version 330 core\n") + kModernFragment},
                 {"uniforms", {{"uColor", {0, 1, 0}}}}}}}}}};
  auto result = service->render(parse(j));
  ASSERT_TRUE(result.ok()) << result.error().message;
  const Image image = decode(result->png);
  // Half the view is 5 tan(22.5 deg) = 2.07 high and 4.14 wide: the centres are 9 px off.
  const std::uint8_t* right = image.pixel(41, 16);
  EXPECT_EQ(right[0], 0);
  EXPECT_EQ(right[1], 255);
  const std::uint8_t* left = image.pixel(23, 16);
  EXPECT_GT(left[0], left[1]);  // the built-in red material
}

// ---- interface presets --------------------------------------------------------------

/// A shader pair of tests/fixtures/shaders/, written in a preset's convention.
json fixture_program(const std::string& vertex, const std::string& fragment) {
  const std::string dir = std::string(SHADEPIPE_SOURCE_DIR) + "/tests/fixtures/shaders/";
  return {{"vertex", read_text(dir + vertex)}, {"fragment", read_text(dir + fragment)}};
}

/// The default sphere, and a torus moved, turned and scaled (uniformly when `uniform`, for
/// shaders that turn normals with the model-view matrix itself) seen from elsewhere.
std::vector<json> preset_scenes(bool uniform) {
  const json scale = uniform ? json{0.9, 0.9, 0.9} : json{1.2, 0.8, 1.0};
  return {{{"width", 128}, {"height", 128}},
          {{"width", 128},
           {"height", 128},
           {"camera", {{"eye", {1, 2, 4}}}},
           {"objects",
            {{{"mesh", {{"primitive", "torus"}}},
              {"transform",
               {{"translate", {0.2, -0.1, 0}},
                {"rotate", {{"axis", {1, 1, 0}}, {"deg", 35}}},
                {"scale", scale}}}}}}}};
}

/// Compares like against_builtin, and checks the candidate's interfaces and warnings.
CompareResult preset_against_builtin(RenderService& service, json j, const char* interface) {
  j["op"] = "compare";
  auto outcome = service.compare(parse(j));
  EXPECT_TRUE(outcome.ok()) << (outcome.ok() ? "" : outcome.error().message);
  if (!outcome.ok()) return {};
  EXPECT_EQ(outcome->candidate.interfaces, std::vector<std::string>{interface});
  EXPECT_TRUE(outcome->reference.interfaces.empty());
  EXPECT_EQ(outcome->candidate.warnings, std::vector<std::string>{});
  return outcome->metrics;
}

TEST(ShaderPresets, AngelReproducesTheBuiltInModel) {
  SERVICE_OR_SKIP(service);
  for (const char* program : {"phong", "gouraud"}) {
    const bool gouraud = std::string(program) == "gouraud";
    for (const json& scene : preset_scenes(gouraud)) {
      SCOPED_TRACE(std::string(program) + " " + scene.dump());
      json j = scene;
      j["shaders"] = fixture_program(std::string("angel/") + program + ".vert",
                                     std::string("angel/") + program + ".frag");
      if (gouraud) j["shading"] = "gouraud";
      const CompareResult r = preset_against_builtin(*service, j, "angel");
      ASSERT_EQ(r.pixels, 128u * 128u);
      EXPECT_LE(r.max_error, 1.0 / 255.0 + 1e-12);
    }
  }
}

TEST(ShaderPresets, LearnOpenGLReproducesTheBuiltInModel) {
  SERVICE_OR_SKIP(service);
  // The materials chapter: Phong's reflected vector, so the reference uses it too.
  for (const json& scene : preset_scenes(false)) {
    SCOPED_TRACE(scene.dump());
    json j = scene;
    j["reflection"] = "phong";
    j["shaders"] = fixture_program("learnopengl/lighting.vert", "learnopengl/materials.frag");
    const CompareResult r = preset_against_builtin(*service, j, "learnopengl");
    ASSERT_EQ(r.pixels, 128u * 128u);
    EXPECT_LE(r.max_error, 1.0 / 255.0 + 1e-12);
  }
  // The basic chapter writes ambientStrength 0.1, specularStrength 0.5 and the exponent 32
  // into the shader: lightColor = Ld and objectColor = kd match the built-in model where
  // ka La = 0.1 kd Ld and ks Ls = 0.5 kd Ld (api/SHADERS.md).
  json basic = {
      {"width", 128},
      {"height", 128},
      {"reflection", "phong"},
      {"lights", {{{"position", {2, 2, 2, 1}}, {"ambient", {1, 1, 1}}}}},
      {"materials",
       {{"m",
         {{"diffuse", {0.8, 0.3, 0.3}},
          {"ambient", {0.08, 0.03, 0.03}},
          {"specular", {0.4, 0.15, 0.15}},
          {"shininess", 32}}}}},
      {"objects", {{{"material", "m"}}}},
      {"shaders", fixture_program("learnopengl/lighting.vert", "learnopengl/basic_lighting.frag")}};
  const CompareResult r = preset_against_builtin(*service, basic, "learnopengl");
  EXPECT_LE(r.max_error, 1.0 / 255.0 + 1e-12);
}

TEST(ShaderPresets, LearnOpenGLLightsByTypeReproduceTheBuiltInModel) {
  SERVICE_OR_SKIP(service);
  // In the request's order: a point light, a parallel one, a spot and another point light;
  // dirLight takes light 1, spotLight light 2, pointLights[0] and [1] lights 0 and 3. The
  // ambient terms of the attenuated lights are 0 (LearnOpenGL attenuates them, the model
  // does not).
  json j = {{"width", 128},
            {"height", 128},
            {"reflection", "phong"},
            {"lights",
             {{{"position", {2, 2, 2, 1}},
               {"ambient", {0, 0, 0}},
               {"diffuse", {0.5, 0.4, 0.3}},
               {"attenuation", {1, 0.1, 0.05}}},
              {{"position", {0.3, 0.5, 1, 0}},
               {"ambient", {0.1, 0.1, 0.1}},
               {"diffuse", {0.3, 0.3, 0.3}},
               {"specular", {0.2, 0.2, 0.2}}},
              {{"position", {0, 0, 3, 1}},
               {"ambient", {0.05, 0, 0}},
               {"diffuse", {0.4, 0.4, 0.6}},
               {"spot", {{"direction", {0, 0, -1}}, {"cutoff_deg", 12}}},
               {"attenuation", {1, 0.05, 0}}},
              {{"position", {-2, 1, 3, 1}}, {"ambient", {0, 0, 0}}, {"diffuse", {0.2, 0.5, 0.2}}}}},
            {"shaders",
             fixture_program("learnopengl/lighting.vert", "learnopengl/multiple_lights.frag")}};
  const CompareResult r = preset_against_builtin(*service, j, "learnopengl");
  ASSERT_EQ(r.pixels, 128u * 128u);
  EXPECT_LE(r.max_error, 1.0 / 255.0 + 1e-12);
  // A fifth light has no struct to go to.
  j["lights"].push_back({{"position", {0, 3, 0, 1}}});
  j.erase("op");
  auto result = service->render(parse(j));
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(result->warnings,
            std::vector<std::string>{
                "the program takes one parallel light (dirLight), 2 point lights (pointLights) "
                "and one spot light (spotLight); the scene's light 4 (counted from 0 in the "
                "request's order) is left out"});
}

TEST(ShaderPresets, RequestNamesWin) {
  SERVICE_OR_SKIP(service);
  json j = {{"width", 32},
            {"height", 32},
            {"shaders", fixture_program("angel/phong.vert", "angel/phong.frag")}};
  j["shaders"]["uniforms"] = {{"AmbientProduct", {0, 0.5, 0, 1}},
                              {"DiffuseProduct", {0, 0, 0, 1}},
                              {"SpecularProduct", {0, 0, 0, 1}}};
  auto result = service->render(parse(j));
  ASSERT_TRUE(result.ok()) << result.error().message;
  const Image image = decode(result->png);
  EXPECT_EQ(image.pixel(16, 16)[0], 0);
  EXPECT_EQ(image.pixel(16, 16)[1], 128);
  EXPECT_EQ(image.pixel(16, 16)[2], 0);
  EXPECT_EQ(result->interfaces, std::vector<std::string>{"angel"});
  // An explicit attribute name wins over the preset's: vPosition is then not fed.
  j["shaders"]["attributes"] = {{"position", "aPosition"}};
  result = service->render(parse(j));
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(decode(result->png).pixel(16, 16)[1], 0);  // nothing reaches the screen
  std::string all;
  for (const std::string& w : result->warnings) all += w + "\n";
  EXPECT_NE(all.find("the program declares no position attribute \"aPosition\": no vertex "
                     "positions reach it; did you mean \"vPosition\"?"),
            std::string::npos)
      << all;
}

TEST(ShaderPresets, TheReplySaysWhichInterfacesWereBound) {
  SERVICE_OR_SKIP(service);
  const json angel = fixture_program("angel/gouraud.vert", "angel/gouraud.frag");
  json j = {{"width", 32},
            {"height", 16},
            {"objects",
             {{{"transform", {{"translate", {-1, 0, 0}}}}, {"shaders", angel}},
              {{"transform", {{"translate", {1, 0, 0}}}}, {"shaders", lecture_program("phong")}},
              {{"transform", {{"translate", {0, 1, 0}}}}}}}};
  auto result = service->render(parse(j));
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(result->interfaces, (std::vector<std::string>{"lecture", "angel"}));
  // Built-in draws only: none.
  result = service->render(parse({{"width", 8}, {"height", 8}}));
  ASSERT_TRUE(result.ok());
  EXPECT_TRUE(result->interfaces.empty());
  // A program that declares no documented name, and one fed through Angel's vColor alone.
  const std::string vertex = std::string("#version 330 core\n") +
                             "in vec4 aPosition;\nin vec4 vColor;\nuniform mat4 uMVP;\n"
                             "out vec4 c;\nvoid main() { c = vColor; gl_Position = uMVP * "
                             "aPosition; }\n";
  const std::string fragment =
      "#version 330 core\nin vec4 c;\nout vec4 o;\nvoid main() { o = c; }\n";
  json none = {{"width", 8},
               {"height", 8},
               {"shaders",
                {{"vertex", vertex},
                 {"fragment", fragment},
                 {"uniforms", {{"uMVP", std::vector<double>(16, 0.0)}}}}}};
  result = service->render(parse(none));
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(result->interfaces, std::vector<std::string>{"angel"});
  EXPECT_EQ(result->warnings, std::vector<std::string>{});  // vColor is the colour attribute
  none["shaders"]["attributes"] = {{"color", "vColor"}};
  result = service->render(parse(none));
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(result->interfaces, std::vector<std::string>{"angel"});
  none["shaders"]["vertex"] = vertex.substr(0, vertex.find("in vec4 vColor")) +
                              "uniform mat4 uMVP;\nvoid main() { gl_Position = uMVP * "
                              "aPosition; }\n";
  none["shaders"]["fragment"] = "#version 330 core\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n";
  none["shaders"].erase("attributes");
  result = service->render(parse(none));
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(result->interfaces, std::vector<std::string>{"none"});
}

// ---- hints ------------------------------------------------------------------------------

std::vector<std::string> render_warnings(RenderService& service, const json& j) {
  auto result = service.render(parse(j));
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  return result.ok() ? result->warnings : std::vector<std::string>{};
}

TEST(ShaderHints, NearMissesOfInterfaceNames) {
  SERVICE_OR_SKIP(service);
  // The lecture's names with the casing of another convention.
  const std::string vertex =
      "#version 330 core\nin vec4 aPosition;\nuniform mat4 uRotate;\nuniform mat4 uView;\n"
      "uniform mat4 uProjection;\nvoid main() { gl_Position = uProjection * uView * uRotate * "
      "aPosition; }\n";
  const std::string fragment =
      "#version 330 core\nuniform vec3 uColor;\nout vec4 c;\nvoid main() { c = vec4(uColor, "
      "1.0); }\n";
  const json j = {{"width", 8},
                  {"height", 8},
                  {"shaders",
                   {{"vertex", vertex},
                    {"fragment", fragment},
                    {"uniforms", {{"uColour", {1, 0, 0}}, {"uColor", {0, 1, 0}}}}}}};
  EXPECT_EQ(render_warnings(*service, j),
            (std::vector<std::string>{
                "uniform \"uRotate\" (mat4) is declared but nothing sets it: it keeps its initial "
                "value; did you mean \"urotate\" (the lecture's interface)? Names are bound only "
                "as written",
                "uniform \"uColour\" in the request is not an active uniform of the program (not "
                "declared, or unused and optimised away); it is ignored; did you mean "
                "\"uColor\"?"}));
}

TEST(ShaderHints, UnfedAttributesSayWhatWouldFeedThem) {
  SERVICE_OR_SKIP(service);
  const std::string vertex =
      "#version 330 core\nin vec4 aPosition;\nin vec4 vColour;\nin vec2 inTex;\n"
      "in vec3 inNormal;\nin vec4 weights;\nuniform mat4 uModelViewProjection;\nout vec4 c;\n"
      "void main() { c = vColour + vec4(inTex, 0.0, 0.0) + vec4(inNormal, 0.0) + weights;\n"
      "  gl_Position = uModelViewProjection * aPosition; }\n";
  const std::string fragment =
      "#version 330 core\nin vec4 c;\nout vec4 o;\nvoid main() { o = c; }\n";
  std::vector<std::string> w = render_warnings(
      *service,
      {{"width", 8}, {"height", 8}, {"shaders", {{"vertex", vertex}, {"fragment", fragment}}}});
  std::sort(w.begin(), w.end());
  EXPECT_EQ(w, (std::vector<std::string>{
                   "attribute \"inNormal\" is not fed and reads a constant (0, 0, 0, 1); did you "
                   "mean \"aNormal\"? Or \"attributes\": {\"normal\": \"inNormal\"} feeds it the "
                   "mesh's object-space normals",
                   "attribute \"inTex\" is not fed and reads a constant (0, 0, 0, 1); "
                   "\"attributes\": {\"texcoord\": \"inTex\"} feeds it the mesh's texture "
                   "coordinates (glTF TEXCOORD_0, an inline mesh's \"texcoords\")",
                   "attribute \"vColour\" is not fed and reads a constant (0, 0, 0, 1); did you "
                   "mean \"vColor\"? Or \"attributes\": {\"color\": \"vColour\"} feeds it the "
                   "mesh's vertex colours (glTF COLOR_0, an inline mesh's \"colors\")",
                   "attribute \"weights\" is not fed and reads a constant (0, 0, 0, 1); "
                   "shadepipe feeds positions to \"aPosition\", normals to \"aNormal\", vertex "
                   "colours to \"aColor\" and texture coordinates to \"aTexCoord\"; "
                   "\"attributes\" renames them"}));
}

TEST(ShaderHints, UnmappedLearnOpenGLNames) {
  SERVICE_OR_SKIP(service);
  const std::string fragment =
      "#version 330 core\nstruct Light { vec3 position; vec3 direction; float cutOff;\n"
      "  float outerCutOff; vec3 diffuse; };\nuniform Light light;\nin vec3 FragPos;\n"
      "in vec3 Normal;\nout vec4 FragColor;\nvoid main() {\n"
      "  vec3 L = normalize(light.position - FragPos);\n"
      "  float theta = dot(L, normalize(-light.direction));\n"
      "  float i = clamp((theta - light.outerCutOff) / (light.cutOff - light.outerCutOff), "
      "0.0, 1.0);\n"
      "  FragColor = vec4(light.diffuse * i * max(dot(normalize(Normal), L), 0.0), 1.0);\n}\n";
  json j = {
      {"width", 8},
      {"height", 8},
      {"lights",
       {{{"position", {0, 0, 3, 1}}, {"spot", {{"direction", {0, 0, -1}}, {"cutoff_deg", 20}}}},
        {{"position", {0, 1, 0, 0}}}}},
      {"shaders",
       {{"vertex", read_text(std::string(SHADEPIPE_SOURCE_DIR) +
                             "/tests/fixtures/shaders/learnopengl/lighting.vert")},
        {"fragment", fragment}}}};
  EXPECT_EQ(render_warnings(*service, j),
            (std::vector<std::string>{
                "uniform \"light.outerCutOff\" (float) is not bound: the built-in model's spot "
                "cone has a hard edge at cutOff and no outer cone for a soft one; it keeps its "
                "initial value unless \"uniforms\" gives it",
                "the program takes 1 light but the scene has 2; the rest are left out"}));
}

TEST(ShaderHints, AngelLightPositionMultipliedByTheShader) {
  SERVICE_OR_SKIP(service);
  // Some of Angel's examples carry the light through ModelView in the shader: LightPosition
  // is then meant in object space, not in the eye space shadepipe binds it in.
  json shaders = fixture_program("angel/gouraud.vert", "angel/gouraud.frag");
  std::string vertex = shaders["vertex"];
  const std::string eye = "LightPosition.xyz - pos";
  ASSERT_NE(vertex.find(eye), std::string::npos);
  vertex.replace(vertex.find(eye), eye.size(), "(ModelView*LightPosition).xyz - pos");
  shaders["vertex"] = vertex;
  json j = {{"width", 64}, {"height", 64}, {"shading", "gouraud"}, {"shaders", shaders}};
  EXPECT_EQ(render_warnings(*service, j),
            std::vector<std::string>{
                "the vertex shader computes ModelView * LightPosition, but LightPosition is "
                "bound in eye space already (api/SHADERS.md, Angel's interface): the product "
                "moves the light with the object; give \"LightPosition\" in \"uniforms\", in "
                "object space, if that is the application's convention"});
  // Given in object space (the sphere's model matrix is the identity: the world position),
  // it matches the built-in model, and the warning is gone.
  j["shaders"]["uniforms"] = {{"LightPosition", {2, 2, 2, 1}}};
  const CompareResult r = preset_against_builtin(*service, j, "angel");
  EXPECT_LE(r.max_error, 1.0 / 255.0 + 1e-12);
}

TEST(ShaderHints, MissingVersionLineComesFirst) {
  SERVICE_OR_SKIP(service);
  // A template whose #version line is commented out: GLSL 1.10 knows neither layout nor out.
  const std::string fragment =
      "// #version 330 core\nlayout(location = 0) out vec4 color;\nuniform vec3 uColor;\n"
      "void main() { color = vec4(uColor, 1.0); }\n";
  const Error e = fragment_failure(*service, fragment);
  ASSERT_TRUE(e.shader);
  ASSERT_FALSE(e.shader->errors.empty());
  const ShaderDiagnostic& first = e.shader->errors[0];
  std::string located = "line " + std::to_string(first.line);
  if (first.column > 0) located += ":" + std::to_string(first.column);
  EXPECT_EQ(e.message,
            "the fragment shader does not compile: it has no #version line, so it is compiled as "
            "GLSL 1.10, but its syntax needs #version 330 or newer (\"out\" fragment outputs and "
            "layout qualifiers); " +
                located + ": " + first.message);
  // The structured diagnostics stay the driver's.
  EXPECT_EQ(e.shader->log.find("#version line"), std::string::npos);
  EXPECT_EQ(first.message.find("#version line"), std::string::npos);
}

}  // namespace
}  // namespace shadepipe::server
