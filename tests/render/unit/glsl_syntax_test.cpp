// The GLSL syntax scanner (program/glsl_syntax.hpp): the vertex inputs a source declares,
// the products of two names it forms and the version its syntax needs, comments,
// preprocessor lines and function parameters aside.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "program/glsl_syntax.hpp"

namespace shadepipe::detail {
namespace {

TEST(GlslSyntax, VertexInputs) {
  EXPECT_EQ(declared_vertex_inputs("#version 330 core\n"
                                   "layout (location = 0) in vec3 aPos;\n"
                                   "in vec3 aNormal, aColor;\n"
                                   "out vec3 vPosition;\n"
                                   "// in vec4 vPosition;\n"
                                   "/* attribute vec4 vNormal; */\n"
                                   "uniform mat4 model;\n"
                                   "void f(in vec3 vTexCoord) {}\n"
                                   "void main() { gl_Position = vec4(aPos, 1.0); }\n"),
            (std::vector<std::string>{"aPos", "aNormal", "aColor"}));
  EXPECT_EQ(declared_vertex_inputs("attribute highp vec4 vPosition;\nvarying vec3 vNormal;\n"),
            std::vector<std::string>{"vPosition"});
}

TEST(GlslSyntax, Products) {
  EXPECT_TRUE(multiplies("vec3 L = (ModelView*LightPosition).xyz;", "ModelView", "LightPosition"));
  EXPECT_TRUE(multiplies("x = View *\n  LightPosition;", "View", "LightPosition"));
  EXPECT_FALSE(
      multiplies("x = ModelView * vPosition; y = LightPosition;", "ModelView", "LightPosition"));
  EXPECT_FALSE(multiplies("// ModelView * LightPosition\n", "ModelView", "LightPosition"));
  EXPECT_FALSE(multiplies("x = uModelView * LightPosition;", "ModelView", "LightPosition"));
}

TEST(GlslSyntax, VersionTheSyntaxNeeds) {
  const SyntaxVersion legacy = syntax_version(
      "attribute vec4 p;\nvarying vec2 t;\nuniform sampler2D texture;\n"
      "void main() { gl_FragColor = texture2D(texture, t); }\n",
      true);
  EXPECT_EQ(legacy.number, 110);
  EXPECT_TRUE(legacy.reasons.empty());
  const SyntaxVersion core = syntax_version(
      "// #version 330 core\nlayout(location = 0) out vec4 color;\nin vec2 t;\n"
      "uniform sampler2D s;\nvoid main() { color = texture(s, t); }\n",
      true);
  EXPECT_EQ(core.number, 330);
  EXPECT_FALSE(core.es);
  EXPECT_EQ(core.directive(), "#version 330");
  EXPECT_EQ(core.reasons,
            (std::vector<std::string>{"\"out\" fragment outputs", "\"in\"/\"out\" variables",
                                      "layout qualifiers", "texture()"}));
  const SyntaxVersion inverse =
      syntax_version("in vec3 n;\nuniform mat4 m;\nvoid main() { mat4 i = inverse(m); }\n", false);
  EXPECT_EQ(inverse.directive(), "#version 140");
  EXPECT_EQ(syntax_version("void main() { mat2 t = transpose(mat2(1.0)); }", false).number, 120);
  EXPECT_EQ(syntax_version("flat varying int k;", false).number, 130);
  EXPECT_EQ(syntax_version("uniform dvec3 d;", false).number, 400);
  EXPECT_EQ(syntax_version("uniform Block { vec4 c; };", false).number, 140);
}

TEST(GlslSyntax, PrecisionMeansES) {
  const SyntaxVersion webgl = syntax_version(
      "precision mediump float;\nvarying vec4 c;\nvoid main() { gl_FragColor = c; }\n", true);
  EXPECT_TRUE(webgl.es);
  EXPECT_EQ(webgl.directive(), "#version 100");
  EXPECT_EQ(webgl.reasons, std::vector<std::string>{"precision statements"});
  const SyntaxVersion es3 = syntax_version(
      "precision highp float;\nin vec4 c;\nout vec4 o;\nvoid main() { o = c; }\n", true);
  EXPECT_EQ(es3.directive(), "#version 300 es");
}

}  // namespace
}  // namespace shadepipe::detail
