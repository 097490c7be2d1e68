// The interface a custom program is bound through (api/SHADERS.md), without GL calls: the
// table of GLSL uniform types, the values the documented names take for one draw (the
// lecture's names and the modern set here; Angel's and LearnOpenGL's presets in
// preset_interfaces.hpp), and the check of a request's uniform value against a declared type. The
// renderer asks the linked program what it declares and fills in what this file computes, so that
// this part is unit-tested without a context.
#pragma once

#include <GL/glcorearb.h>

#include <glm/glm.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/scene.hpp>
#include <shadepipe/shaders.hpp>

#include "scene/frame.hpp"

namespace shadepipe::detail {

/// A GLSL uniform type. base: 'f' float, 'd' double, 'i' int, 'u' uint, 'b' bool, 'o' opaque
/// (samplers, images, atomic counters: nothing a request can set).
struct GlslType {
  GLenum gl = 0;
  std::string_view name = "unknown";
  char base = 'o';
  int columns = 1;  ///< matrices: columns; else 1
  int rows = 1;     ///< matrices: rows; vectors: components
  int components() const { return columns * rows; }
  bool is_matrix() const { return columns > 1; }
};

/// The type for a GL type enum; an opaque type named "opaque" for anything not in the table.
GlslType glsl_type(GLenum type);

/// An active uniform as the linked program reports it.
struct DeclaredUniform {
  std::string name;  ///< without a trailing "[0]"
  GlslType type;
  int size = 1;        ///< array length (active part); 1 for a non-array
  bool array = false;  ///< GL reported it as an array ("name[0]")
};

/// The draw a value is computed for.
struct DrawInputs {
  const Scene* scene = nullptr;
  const Frame* frame = nullptr;
  const EyeObject* object = nullptr;
};

/// translate * rotate * scale of a model matrix. When the linear part is not a rotation
/// times a non-zero axis scale (a shear, a zero scale), rotate holds the whole linear part
/// and scale is the identity, so that translate * rotate * scale == model always.
struct TrsMatrices {
  glm::dmat4 translate{1.0}, rotate{1.0}, scale{1.0};
};
TrsMatrices decompose_model(const glm::dmat4& model);

/// How many lights the program's light interface can take: the largest light index it
/// declares plus one (uLights[i]..., or the array length of light_position and friends);
/// 1 for the non-array lecture names, a single uLight struct or the presets' single-light
/// names; 0 when it declares none. (LearnOpenGL's lights by type: typed_light_room.)
int light_capacity(const std::vector<DeclaredUniform>& uniforms);

/// The value of a documented interface name for this draw: `values` holds `elements`
/// elements of the declared type. nullopt when the name is not part of the interface. When
/// it is but the declared type does not fit, nullopt and `problem` says why.
struct InterfaceValue {
  std::vector<double> values;
  int elements = 1;
};
std::optional<InterfaceValue> interface_value(const DeclaredUniform& uniform,
                                              const DrawInputs& draw, int capacity,
                                              std::string& problem);

/// Checks a request's value against a declared uniform (or one element of it when
/// `element` is true). On success returns "" and sets `elements` (how many array elements
/// the value fills, at most uniform.size); else the reason, naming the declared type.
std::string check_uniform_value(const UniformValue& value, const DeclaredUniform& uniform,
                                bool element, int& elements);

/// "uLights[0].position" -> "uLights[0].position" (unchanged) but a JSON pointer token:
/// "~" and "/" escaped as RFC 6901 has it.
std::string pointer_token(std::string_view name);

}  // namespace shadepipe::detail
