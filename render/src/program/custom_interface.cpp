// The documented interface of custom programs, computed on the CPU in double; see
// custom_interface.hpp and api/SHADERS.md (which this file must match name for name).
#include "program/custom_interface.hpp"

#include "program/interface_values.hpp"
#include "program/preset_interfaces.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>

#include <shadepipe/json/json_text.hpp>

namespace shadepipe::detail {

namespace {

constexpr std::array kTypes{
    GlslType{GL_FLOAT, "float", 'f', 1, 1},
    GlslType{GL_FLOAT_VEC2, "vec2", 'f', 1, 2},
    GlslType{GL_FLOAT_VEC3, "vec3", 'f', 1, 3},
    GlslType{GL_FLOAT_VEC4, "vec4", 'f', 1, 4},
    GlslType{GL_DOUBLE, "double", 'd', 1, 1},
    GlslType{GL_DOUBLE_VEC2, "dvec2", 'd', 1, 2},
    GlslType{GL_DOUBLE_VEC3, "dvec3", 'd', 1, 3},
    GlslType{GL_DOUBLE_VEC4, "dvec4", 'd', 1, 4},
    GlslType{GL_INT, "int", 'i', 1, 1},
    GlslType{GL_INT_VEC2, "ivec2", 'i', 1, 2},
    GlslType{GL_INT_VEC3, "ivec3", 'i', 1, 3},
    GlslType{GL_INT_VEC4, "ivec4", 'i', 1, 4},
    GlslType{GL_UNSIGNED_INT, "uint", 'u', 1, 1},
    GlslType{GL_UNSIGNED_INT_VEC2, "uvec2", 'u', 1, 2},
    GlslType{GL_UNSIGNED_INT_VEC3, "uvec3", 'u', 1, 3},
    GlslType{GL_UNSIGNED_INT_VEC4, "uvec4", 'u', 1, 4},
    GlslType{GL_BOOL, "bool", 'b', 1, 1},
    GlslType{GL_BOOL_VEC2, "bvec2", 'b', 1, 2},
    GlslType{GL_BOOL_VEC3, "bvec3", 'b', 1, 3},
    GlslType{GL_BOOL_VEC4, "bvec4", 'b', 1, 4},
    GlslType{GL_FLOAT_MAT2, "mat2", 'f', 2, 2},
    GlslType{GL_FLOAT_MAT3, "mat3", 'f', 3, 3},
    GlslType{GL_FLOAT_MAT4, "mat4", 'f', 4, 4},
    GlslType{GL_FLOAT_MAT2x3, "mat2x3", 'f', 2, 3},
    GlslType{GL_FLOAT_MAT2x4, "mat2x4", 'f', 2, 4},
    GlslType{GL_FLOAT_MAT3x2, "mat3x2", 'f', 3, 2},
    GlslType{GL_FLOAT_MAT3x4, "mat3x4", 'f', 3, 4},
    GlslType{GL_FLOAT_MAT4x2, "mat4x2", 'f', 4, 2},
    GlslType{GL_FLOAT_MAT4x3, "mat4x3", 'f', 4, 3},
    GlslType{GL_DOUBLE_MAT2, "dmat2", 'd', 2, 2},
    GlslType{GL_DOUBLE_MAT3, "dmat3", 'd', 3, 3},
    GlslType{GL_DOUBLE_MAT4, "dmat4", 'd', 4, 4},
    GlslType{GL_DOUBLE_MAT2x3, "dmat2x3", 'd', 2, 3},
    GlslType{GL_DOUBLE_MAT2x4, "dmat2x4", 'd', 2, 4},
    GlslType{GL_DOUBLE_MAT3x2, "dmat3x2", 'd', 3, 2},
    GlslType{GL_DOUBLE_MAT3x4, "dmat3x4", 'd', 3, 4},
    GlslType{GL_DOUBLE_MAT4x2, "dmat4x2", 'd', 4, 2},
    GlslType{GL_DOUBLE_MAT4x3, "dmat4x3", 'd', 4, 3},
};

/// Splits "uLights[3].position" into 3 and "position"; "uLight.position" into 0 and
/// "position". False for anything else.
bool light_member(std::string_view name, int& index, std::string_view& member) {
  if (name.starts_with("uLight.")) {
    index = 0;
    member = name.substr(7);
    return true;
  }
  if (!name.starts_with("uLights[")) return false;
  const std::size_t close = name.find("].", 8);
  if (close == std::string_view::npos) return false;
  const auto [p, ec] = std::from_chars(name.data() + 8, name.data() + close, index);
  if (ec != std::errc() || p != name.data() + close || index < 0) return false;
  member = name.substr(close + 2);
  return true;
}

constexpr std::array<std::string_view, 6> kLectureLightNames{
    "light_position", "light_ambient", "light_diffuse",
    "light_specular", "light_att",     "light_spot_direction"};

/// One element of a lecture light name, for light i.
bool lecture_light(std::string_view name, const GlslType& t, const DrawInputs& d, std::size_t i,
                   std::vector<double>& out) {
  const Light& l = d.scene->lights[i];
  if (name == "light_position") return push_position(out, t, world_position(d, i));
  if (name == "light_ambient") return push_colour(out, t, l.ambient, 1.0);
  if (name == "light_diffuse") return push_colour(out, t, l.diffuse, 1.0);
  if (name == "light_specular") return push_colour(out, t, l.specular, 1.0);
  if (name == "light_att") {
    if (!is_float_vec(t, 3)) return false;
    push(out, l.position.w == 0.0 ? glm::dvec3(1.0, 0.0, 0.0) : l.attenuation);
    return true;
  }
  return false;
}

/// One member of a modern light struct, for light i.
bool modern_light(std::string_view member, const GlslType& t, const DrawInputs& d, std::size_t i,
                  std::vector<double>& out) {
  const EyeLight& e = d.frame->lights[i];
  if (member == "position") return push_position(out, t, eye_position(d, i));
  if (member == "ambient") return push_colour(out, t, e.ambient, 1.0);
  if (member == "diffuse") return push_colour(out, t, e.diffuse, 1.0);
  if (member == "specular") return push_colour(out, t, e.specular, 1.0);
  if (member == "attenuation") {
    if (!is_float_vec(t, 3)) return false;
    push(out, e.kind == LightKind::parallel ? glm::dvec3(1.0, 0.0, 0.0) : e.attenuation);
    return true;
  }
  if (member == "spotDirection") {
    if (!is_float_vec(t, 3)) return false;
    push(out, e.kind == LightKind::spot ? e.direction : glm::dvec3(0.0, 0.0, -1.0));
    return true;
  }
  if (member == "spotCosCutoff")
    return push_scalar(out, t, e.kind == LightKind::spot ? e.cos_cutoff : -1.0);
  if (member == "spotExponent")
    return push_scalar(out, t, e.kind == LightKind::spot ? e.exponent : 0.0);
  return false;
}

bool is_modern_light_member(std::string_view member) {
  for (std::string_view m : {"position", "ambient", "diffuse", "specular", "attenuation",
                             "spotDirection", "spotCosCutoff", "spotExponent"})
    if (member == m) return true;
  return false;
}

/// A non-light, non-array interface name.
bool single_value(std::string_view name, const GlslType& t, const DrawInputs& d,
                  std::vector<double>& out, bool& known) {
  known = true;
  const EyeObject& o = *d.object;
  const Material& m = *o.material;
  const glm::dmat4& model = o.object->model;
  if (name == "uscale") return push_matrix(out, t, decompose_model(model).scale);
  if (name == "utranslate") return push_matrix(out, t, decompose_model(model).translate);
  if (name == "urotate") return push_matrix(out, t, decompose_model(model).rotate);
  if (name == "uView") return push_matrix(out, t, d.frame->view);
  if (name == "uProjection") return push_matrix(out, t, d.frame->projection);
  if (name == "uModel") return push_matrix(out, t, model);
  if (name == "uModelView") return push_matrix(out, t, o.model_view);
  if (name == "uModelViewProjection")
    return push_matrix(out, t, d.frame->projection * o.model_view);
  if (name == "uNormalMatrix") return push_matrix(out, t, normal_matrix_of(o));
  if (name == "uCameraPosition") return push_position(out, t, glm::dvec4(d.frame->camera.eye, 1.0));
  if (name == "uViewportSize") {
    if (!is_float_vec(t, 2)) return false;
    out.insert(out.end(), {double(d.scene->width), double(d.scene->height)});
    return true;
  }
  if (name == "global_ambient" || name == "uGlobalAmbient")
    return push_colour(out, t, d.scene->global_ambient, 1.0);
  if (name == "material_ambient" || name == "uMaterial.ambient")
    return push_colour(out, t, m.ambient, 1.0);
  if (name == "material_diffuse" || name == "uMaterial.diffuse")
    return push_colour(out, t, glm::dvec3(m.diffuse), m.diffuse.a);
  if (name == "material_specular" || name == "uMaterial.specular")
    return push_colour(out, t, m.specular, 1.0);
  if (name == "material_emission" || name == "uMaterial.emission")
    return push_colour(out, t, m.emission, 1.0);
  if (name == "material_shininess" || name == "uMaterial.shininess")
    return push_scalar(out, t, m.shininess);
  known = false;
  return false;
}

std::string expected_types(std::string_view name) {
  if (name == "uNormalMatrix" || name == "uView" || name == "uscale" || name == "urotate" ||
      name == "utranslate" || name == "uModel" || name == "uModelView" ||
      name == "uModelViewProjection" || name == "uProjection")
    return "mat4 or mat3";
  if (name == "light_att" || name.ends_with(".attenuation") || name.ends_with(".spotDirection"))
    return "vec3";
  if (name == "uViewportSize") return "vec2";
  if (name.ends_with("shininess") || name.ends_with("Cutoff") || name.ends_with("Exponent"))
    return "float";
  if (name == "light_count" || name == "uLightCount") return "int";
  return "vec4 or vec3";
}

}  // namespace

GlslType glsl_type(GLenum type) {
  for (const GlslType& t : kTypes)
    if (t.gl == type) return t;
  GlslType opaque;
  opaque.gl = type;
  opaque.name = "opaque";
  return opaque;
}

TrsMatrices decompose_model(const glm::dmat4& model) {
  TrsMatrices out;
  out.translate[3] = glm::dvec4(glm::dvec3(model[3]), 1.0);
  const glm::dmat3 linear(model);
  glm::dvec3 s(glm::length(linear[0]), glm::length(linear[1]), glm::length(linear[2]));
  bool rotation_times_scale = s.x > 0.0 && s.y > 0.0 && s.z > 0.0;
  for (int a = 0; a < 3 && rotation_times_scale; ++a)
    for (int b = a + 1; b < 3; ++b)
      if (std::abs(glm::dot(linear[a], linear[b])) > 1e-9 * s[a] * s[b])
        rotation_times_scale = false;
  // Model matrices are affine here; a projective last row would not be translate * linear.
  const bool affine =
      model[0][3] == 0.0 && model[1][3] == 0.0 && model[2][3] == 0.0 && model[3][3] == 1.0;
  if (!rotation_times_scale || !affine) {
    out.rotate = model;
    out.rotate[3] = glm::dvec4(0.0, 0.0, 0.0, 1.0);
    if (!affine) {
      out.translate = glm::dmat4(1.0);
      out.rotate = model;
    }
    return out;
  }
  glm::dmat3 r(linear[0] / s.x, linear[1] / s.y, linear[2] / s.z);
  if (glm::determinant(r) < 0.0) {  // a mirror: carried by the scale, so rotate stays proper
    r[0] = -r[0];
    s.x = -s.x;
  }
  out.rotate = glm::dmat4(r);
  out.scale = glm::dmat4(1.0);
  out.scale[0][0] = s.x;
  out.scale[1][1] = s.y;
  out.scale[2][2] = s.z;
  return out;
}

int light_capacity(const std::vector<DeclaredUniform>& uniforms) {
  int capacity = 0;
  for (const DeclaredUniform& u : uniforms) {
    int index = 0;
    std::string_view member;
    if (light_member(u.name, index, member)) {
      capacity = std::max(capacity, index + 1);
      continue;
    }
    for (std::string_view n : kLectureLightNames)
      if (u.name == n) capacity = std::max(capacity, u.size);
    if (preset_takes_light_zero(u.name)) capacity = std::max(capacity, 1);
  }
  return capacity;
}

std::optional<InterfaceValue> interface_value(const DeclaredUniform& u, const DrawInputs& d,
                                              int capacity, std::string& problem) {
  problem.clear();
  const std::size_t lights = d.scene->lights.size();
  const auto mismatch = [&](std::string_view expected = {}) -> std::optional<InterfaceValue> {
    problem =
        "uniform \"" + u.name + "\" is declared " + std::string(u.type.name) +
        (u.array ? "[" + std::to_string(u.size) + "]" : "") + ", but the interface binds it as " +
        (expected.empty() ? expected_types(u.name) : std::string(expected)) + "; it is left unset";
    return std::nullopt;
  };
  InterfaceValue v;
  if (u.name == "light_count" || u.name == "uLightCount") {
    if (!push_scalar(v.values, u.type, double(std::min<std::size_t>(lights, capacity))))
      return mismatch();
    return v;
  }
  for (std::string_view n : kLectureLightNames) {
    if (u.name != n) continue;
    if (n == "light_spot_direction") {
      // World-space spot axis of each light; (0, 0, 0) for lights without a spot.
      v.elements = u.size;
      for (int i = 0; i < u.size; ++i) {
        const std::size_t li = static_cast<std::size_t>(i);
        if (!push_vec3(v.values, u.type, li < lights ? world_spot_axis(d, li) : glm::dvec3(0.0)))
          return mismatch();
      }
      return v;
    }
    v.elements = u.size;
    for (int i = 0; i < u.size; ++i) {
      const std::size_t li = static_cast<std::size_t>(i);
      if (li < lights) {
        if (!lecture_light(n, u.type, d, li, v.values)) return mismatch();
      } else {
        v.values.insert(v.values.end(), static_cast<std::size_t>(u.type.components()), 0.0);
      }
    }
    return v;
  }
  int index = 0;
  std::string_view member;
  if (light_member(u.name, index, member) && is_modern_light_member(member)) {
    // A member of a light struct; an array member (uLights[0].x[2]) is not in the interface.
    if (u.array) return mismatch();
    if (static_cast<std::size_t>(index) >= lights) {
      v.values.assign(static_cast<std::size_t>(u.type.components()), 0.0);
      return v;
    }
    if (!modern_light(member, u.type, d, static_cast<std::size_t>(index), v.values))
      return mismatch();
    return v;
  }
  if (PresetValue preset = preset_value(u, d); preset.known) {
    if (preset.value) return preset.value;
    return mismatch(preset.expected);
  }
  bool known = false;
  if (single_value(u.name, u.type, d, v.values, known)) {
    if (u.array) return mismatch();
    return v;
  }
  if (known) return mismatch();
  return std::nullopt;
}

std::string check_uniform_value(const UniformValue& value, const DeclaredUniform& u, bool element,
                                int& elements) {
  const std::string declared =
      std::string(u.type.name) + (u.array && !element ? "[" + std::to_string(u.size) + "]" : "");
  if (u.type.base == 'o')
    return "is an opaque uniform (a sampler, image or atomic counter): its value cannot be "
           "set; a sampler's texture is given in \"textures\" by the sampler's name";
  const std::size_t per = static_cast<std::size_t>(u.type.components());
  const std::size_t n = value.values.size();
  const std::size_t max_elements = element ? 1 : static_cast<std::size_t>(u.size);
  const auto count_text = [&] { return std::to_string(n) + (n == 1 ? " value" : " values"); };
  if (n == 0 || n % per != 0 || (n / per > max_elements && !(u.array && !element))) {
    std::string want = std::to_string(per) + (per == 1 ? " value" : " values");
    if (u.array && !element)
      want += " per element, for up to " + std::to_string(u.size) + " elements";
    return "is declared " + declared + " (" + want + "), but the request gives " + count_text();
  }
  elements = static_cast<int>(std::min(n / per, max_elements));
  const bool is_bool = value.kind == UniformValue::Kind::boolean;
  switch (u.type.base) {
    case 'f':
    case 'd':
      if (is_bool) return "is declared " + declared + ", but the request gives booleans";
      break;
    case 'i':
    case 'u':
      if (is_bool) return "is declared " + declared + ", but the request gives booleans";
      for (double x : value.values) {
        const double lo = u.type.base == 'i' ? -2147483648.0 : 0.0;
        const double hi = u.type.base == 'i' ? 2147483647.0 : 4294967295.0;
        if (std::floor(x) != x || x < lo || x > hi) {
          std::string shown = std::to_string(x);
          if (std::abs(x) < 1e15 && std::floor(x) == x)
            shown = std::to_string(static_cast<std::int64_t>(x));
          return "is declared " + declared + ", but the request's value " + shown + " is not " +
                 (u.type.base == 'i' ? "a 32-bit integer" : "an unsigned 32-bit integer");
        }
      }
      break;
    case 'b':
      break;  // booleans, or numbers (non-zero is true), as glUniform*i has it
  }
  return {};
}

std::string pointer_token(std::string_view name) {
  return pointer_append("", name).substr(1);  // the one RFC 6901 escaper, without its "/"
}

}  // namespace shadepipe::detail
