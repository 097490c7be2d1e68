// Request fields of custom shaders and of the compare op: what parses, what the scene model
// gets, and every rejection with its JSON pointer.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "protocol/request.hpp"

namespace shadepipe::server {
namespace {

using nlohmann::json;

const char* kVert =
    "#version 330 core\nin vec4 aPosition;\nvoid main() { gl_Position = aPosition; }\n";
const char* kFrag = "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n";

json with_shaders(json extra = json::object()) {
  json j = {{"shaders", {{"vertex", kVert}, {"fragment", kFrag}}}};
  for (const auto& [k, v] : extra.items()) j["shaders"][k] = v;
  return j;
}

Error failure(const json& j, const RequestLimits& limits = {}) {
  auto r = parse_request(j, limits);
  EXPECT_FALSE(r.ok()) << j.dump();
  return r.ok() ? Error{} : r.error();
}

TEST(RequestShaders, SourcesAndDefaults) {
  auto r = parse_request(with_shaders());
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->scene.shaders);
  EXPECT_EQ(r->scene.shaders->vertex, kVert);
  EXPECT_EQ(r->scene.shaders->path, "/shaders");
  EXPECT_EQ(r->scene.shaders->attribute(VertexSemantic::position), "aPosition");
  EXPECT_EQ(r->scene.shaders->attribute(VertexSemantic::normal), "aNormal");
  EXPECT_FALSE(r->scene.objects[0].shaders);
}

TEST(RequestShaders, UniformsAreFlattened) {
  auto r = parse_request(with_shaders({{"uniforms",
                                        {{"uF", 0.5},
                                         {"uB", true},
                                         {"uM", {{1, 2}, {3, 4}}},
                                         {"uS", {{"a", 1}, {"b", {2, 3}}}},
                                         {"uArr", json::array({{{"x", 1}}, {{"x", 2}}})},
                                         {"uK[2]", 7}}}}));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto& u = r->scene.shaders->uniforms;
  EXPECT_EQ(u.at("uF").values, (std::vector<double>{0.5}));
  EXPECT_EQ(u.at("uB").kind, UniformValue::Kind::boolean);
  EXPECT_EQ(u.at("uM").values, (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(u.at("uS.a").values, (std::vector<double>{1}));
  EXPECT_EQ(u.at("uS.b").values, (std::vector<double>{2, 3}));
  EXPECT_EQ(u.at("uArr[1].x").values, (std::vector<double>{2}));
  EXPECT_EQ(u.at("uK[2]").values, (std::vector<double>{7}));
}

TEST(RequestShaders, PerObjectShadersAndAttributes) {
  json j = {{"objects",
             {{{"name", "a"}},
              {{"name", "b"},
               {"shaders",
                {{"vertex", kVert},
                 {"fragment", kFrag},
                 {"attributes", {{"position", "inPos"}, {"normal", "inNormal"}}}}}}}}};
  auto r = parse_request(j);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->scene.objects[0].shaders);
  ASSERT_TRUE(r->scene.objects[1].shaders);
  EXPECT_EQ(r->scene.objects[1].shaders->path, "/objects/1/shaders");
  EXPECT_EQ(r->scene.objects[1].shaders->attribute(VertexSemantic::position), "inPos");
}

TEST(RequestShaders, ColourAndTexcoordAttributes) {
  auto r = parse_request(with_shaders({{"attributes", {{"color", "vColor"}, {"texcoord", "uv"}}}}));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->scene.shaders->attribute(VertexSemantic::color), "vColor");
  EXPECT_EQ(r->scene.shaders->attribute(VertexSemantic::texcoord), "uv");
  EXPECT_EQ(r->scene.shaders->attribute(VertexSemantic::position), "aPosition");
  // Two semantics cannot share a name, a default one included.
  const Error e = failure(with_shaders({{"attributes", {{"color", "aNormal"}}}}));
  EXPECT_EQ(e.path, "/shaders/attributes");
  EXPECT_EQ(e.message, "normal and color cannot both be fed to \"aNormal\"");
}

TEST(RequestShaders, Rejections) {
  EXPECT_EQ(failure({{"shaders", {{"vertex", kVert}}}}).path, "/shaders/fragment");
  EXPECT_EQ(failure({{"shaders", {{"vertex", kVert}, {"fragment", 3}}}}).path, "/shaders/fragment");
  EXPECT_EQ(failure({{"shaders", {{"vertex", "  \n"}, {"fragment", kFrag}}}}).path,
            "/shaders/vertex");
  EXPECT_EQ(failure(with_shaders({{"geometry", "x"}})).path, "/shaders/geometry");
  EXPECT_EQ(failure(with_shaders({{"uniforms", {{"1bad", 1}}}})).path, "/shaders/uniforms/1bad");
  EXPECT_EQ(failure(with_shaders({{"uniforms", {{"u", "red"}}}})).path, "/shaders/uniforms/u");
  EXPECT_EQ(failure(with_shaders({{"uniforms", {{"u", {1, true}}}}})).path,
            "/shaders/uniforms/u/1");
  EXPECT_EQ(failure(with_shaders({{"uniforms", {{"u", json::array()}}}})).path,
            "/shaders/uniforms/u");
  EXPECT_EQ(failure(with_shaders({{"attributes", {{"tangent", "t"}}}})).path,
            "/shaders/attributes/tangent");
  EXPECT_EQ(failure(with_shaders({{"attributes", {{"position", "gl_Vertex"}}}})).path,
            "/shaders/attributes/position");
  EXPECT_EQ(failure({{"objects", {{{"shaders", {{"vertex", kVert}}}}}}}).path,
            "/objects/0/shaders/fragment");
}

TEST(RequestShaders, SourceSizeLimit) {
  RequestLimits limits;
  limits.max_shader_bytes = 16;
  const Error e = failure(with_shaders(), limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/shaders/vertex");
  EXPECT_NE(e.message.find("--max-shader-bytes"), std::string::npos);
}

TEST(RequestCompare, DefaultReferenceIsTheBuiltInModel) {
  json j = with_shaders();
  j["op"] = "compare";
  j["objects"] = {{{"shaders", {{"vertex", kVert}, {"fragment", kFrag}}}}};
  j["tolerance"] = {{"fail", 0.02}, {"fail_percent", 0.5}, {"shift", 1}, {"alpha", false}};
  j["heatmap"] = {{"scale", 0.25}};
  auto r = parse_request(j);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->op, Op::compare);
  ASSERT_TRUE(r->compare);
  EXPECT_TRUE(r->scene.shaders);
  EXPECT_FALSE(r->compare->reference.shaders);
  EXPECT_FALSE(r->compare->reference.objects[0].shaders);
  EXPECT_DOUBLE_EQ(r->compare->tolerance.fail, 0.02);
  EXPECT_EQ(r->compare->tolerance.shift_tolerance, 1);
  EXPECT_FALSE(r->compare->tolerance.compare_alpha);
  EXPECT_TRUE(r->compare->heatmap);
  EXPECT_DOUBLE_EQ(r->compare->heatmap_scale, 0.25);
}

TEST(RequestCompare, ReferenceIsAMergePatch) {
  json j = {{"op", "compare"}, {"shading", "gouraud"}, {"reference", {{"shading", "phong"}}}};
  auto r = parse_request(j);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->scene.shading, Shading::gouraud);
  EXPECT_EQ(r->compare->reference.shading, Shading::phong);
  j["reference"] = {{"backend", "reference"}};
  r = parse_request(j);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->compare->reference_backend, "reference");
  EXPECT_EQ(r->backend, "");
}

TEST(RequestCompare, Rejections) {
  EXPECT_EQ(failure({{"tolerance", {{"fail", 0.1}}}}).path, "/tolerance");
  EXPECT_EQ(failure({{"op", "compare"}, {"tolerance", {{"fail", -1}}}}).path, "/tolerance/fail");
  EXPECT_EQ(failure({{"op", "compare"}, {"tolerance", {{"fail_percent", 200}}}}).path,
            "/tolerance/fail_percent");
  EXPECT_EQ(failure({{"op", "compare"}, {"tolerance", {{"shift", 9}}}}).path, "/tolerance/shift");
  EXPECT_EQ(failure({{"op", "compare"}, {"tolerance", {{"failpercent", 1}}}}).path,
            "/tolerance/failpercent");
  EXPECT_EQ(failure({{"op", "compare"}, {"reference", {{"shading", "phongg"}}}}).path,
            "/reference/shading");
  EXPECT_EQ(failure({{"op", "compare"}, {"heatmap", {{"scale", 0}}}}).path, "/heatmap/scale");
}

}  // namespace
}  // namespace shadepipe::server
