// Caller-supplied GLSL ("custom shaders", for autograders): the sources of a program that
// replaces the built-in shading model for a scene or one object, the uniform values and
// attribute names a request adds, and which GL profile a source needs. The renderer binds
// the documented interface (api/SHADERS.md) by name, from what the linked program actually
// declares.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/context.hpp>

namespace shadepipe {

/// A uniform value given by the caller: its numbers in GLSL order (matrices column-major,
/// array elements one after another, nested JSON arrays flattened), checked against the
/// uniform's declared type when the program is known.
struct UniformValue {
  enum class Kind {
    number,   ///< numbers (integral or not)
    boolean,  ///< true / false, stored as 1 / 0
  } kind = Kind::number;
  std::vector<double> values;
};

/// Which vertex inputs the renderer feeds, by semantic.
enum class VertexSemantic { position, normal, color, texcoord };

struct CustomShaders {
  std::string vertex;    ///< GLSL source of the vertex stage, as the caller wrote it
  std::string fragment;  ///< GLSL source of the fragment stage
  /// Uniforms by their GLSL name as GL reports it: "uTint", "uLights[1].color", "uKernel"
  /// (a whole array) or "uKernel[2]" (one element).
  std::map<std::string, UniformValue> uniforms;
  /// The attribute name the program uses for a semantic; defaults "aPosition", "aNormal",
  /// "aColor", "aTexCoord".
  std::map<VertexSemantic, std::string> attributes;
  /// JSON pointer of these shaders in the request ("/shaders", "/objects/2/shaders"): the
  /// prefix of the paths of errors about them.
  std::string path = "/shaders";

  /// The attribute name for a semantic, with the default applied.
  std::string attribute(VertexSemantic semantic) const;
};

/// What a source's #version directive says.
struct GlslVersion {
  int number = 110;  ///< 110 when there is no #version directive
  bool explicit_directive = false;
  bool es = false;             ///< "#version 100" or "... es"
  bool compatibility = false;  ///< "... compatibility"
  int line = 0;                ///< 1-based line of the directive; 0 when absent
};

/// Reads the #version directive, which GLSL allows only after comments and white space.
GlslVersion glsl_version(std::string_view source);

/// The context profile a source needs: compatibility for no #version, a version below 140
/// (other than ES), or the compatibility keyword; core otherwise.
GlProfile required_profile(std::string_view source);
/// Compatibility when either stage needs it.
GlProfile required_profile(const CustomShaders& shaders);

}  // namespace shadepipe
