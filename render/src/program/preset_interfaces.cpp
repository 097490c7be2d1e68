// Angel's and LearnOpenGL's names (preset_interfaces.hpp), as api/SHADERS.md lists them.
// Angel's shaders light in eye space (vshader53 compares LightPosition with ModelView *
// vPosition) with products of light and material precomputed by the application;
// LearnOpenGL's light in world space (FragPos = model * aPos, viewPos the camera).
#include "program/preset_interfaces.hpp"

#include <algorithm>
#include <array>
#include <charconv>

#include "program/glsl_syntax.hpp"
#include "program/interface_values.hpp"

namespace shadepipe::detail {

namespace {

using namespace std::string_view_literals;

constexpr std::string_view kMatrix = "mat4 or mat3";
constexpr std::string_view kColour = "vec4 or vec3";
constexpr std::string_view kVec3 = "vec3";
constexpr std::string_view kScalar = "float";

/// Angel's spellings: the C++ editions' own, the WebGL editions' camelCase and u-prefixed.
struct Spelling {
  std::string_view name, canonical;
};
constexpr std::array kAngelSpellings{
    Spelling{"ModelView", "ModelView"},
    Spelling{"modelViewMatrix", "ModelView"},
    Spelling{"uModelViewMatrix", "ModelView"},
    Spelling{"Projection", "Projection"},
    Spelling{"projectionMatrix", "Projection"},
    Spelling{"uProjectionMatrix", "Projection"},
    Spelling{"Model", "Model"},
    Spelling{"View", "View"},
    Spelling{"NormalMatrix", "NormalMatrix"},
    Spelling{"normalMatrix", "NormalMatrix"},
    Spelling{"AmbientProduct", "AmbientProduct"},
    Spelling{"ambientProduct", "AmbientProduct"},
    Spelling{"uAmbientProduct", "AmbientProduct"},
    Spelling{"DiffuseProduct", "DiffuseProduct"},
    Spelling{"diffuseProduct", "DiffuseProduct"},
    Spelling{"uDiffuseProduct", "DiffuseProduct"},
    Spelling{"SpecularProduct", "SpecularProduct"},
    Spelling{"specularProduct", "SpecularProduct"},
    Spelling{"uSpecularProduct", "SpecularProduct"},
    Spelling{"LightPosition", "LightPosition"},
    Spelling{"lightPosition", "LightPosition"},
    Spelling{"uLightPosition", "LightPosition"},
    Spelling{"Shininess", "Shininess"},
    Spelling{"shininess", "Shininess"},
    Spelling{"uShininess", "Shininess"},
};

std::string_view angel_canonical(std::string_view name) {
  for (const Spelling& s : kAngelSpellings)
    if (s.name == name) return s.canonical;
  return {};
}

/// `values` by reference: it is read once every argument is evaluated, the push that
/// fills it included.
PresetValue result(bool fits, std::vector<double>& values, std::string_view expected) {
  PresetValue r;
  r.known = true;
  r.expected = expected;
  if (fits) r.value = InterfaceValue{std::move(values), 1};
  return r;
}

PresetValue angel(std::string_view canonical, const GlslType& t, const DrawInputs& d) {
  const EyeObject& o = *d.object;
  const Material& m = *o.material;
  const bool lit = !d.frame->lights.empty();
  const EyeLight none;
  const EyeLight& l = lit ? d.frame->lights[0] : none;
  std::vector<double> v;
  if (canonical == "ModelView") return result(push_matrix(v, t, o.model_view), v, kMatrix);
  if (canonical == "Projection") return result(push_matrix(v, t, d.frame->projection), v, kMatrix);
  if (canonical == "Model") return result(push_matrix(v, t, o.object->model), v, kMatrix);
  if (canonical == "View") return result(push_matrix(v, t, d.frame->view), v, kMatrix);
  if (canonical == "NormalMatrix")
    return result(push_matrix(v, t, normal_matrix_of(o)), v, "mat3 or mat4");
  const double alpha = lit ? 1.0 : 0.0;
  if (canonical == "AmbientProduct")
    return result(push_colour(v, t, lit ? l.ambient * m.ambient : glm::dvec3(0.0), alpha), v,
                  kColour);
  if (canonical == "DiffuseProduct")
    return result(push_colour(v, t, lit ? l.diffuse * glm::dvec3(m.diffuse) : glm::dvec3(0.0),
                              lit ? m.diffuse.a : 0.0),
                  v, kColour);
  if (canonical == "SpecularProduct")
    return result(push_colour(v, t, lit ? l.specular * m.specular : glm::dvec3(0.0), alpha), v,
                  kColour);
  if (canonical == "LightPosition")
    return result(push_position(v, t, lit ? eye_position(d, 0) : glm::dvec4(0.0)), v, kColour);
  return result(push_scalar(v, t, m.shininess), v, kScalar);  // Shininess
}

/// A LearnOpenGL light struct member: "light.", "dirLight.", "pointLights[i].",
/// "spotLight." and the member. False for anything else.
bool learnopengl_light(std::string_view name, std::string_view& prefix, int& index,
                       std::string_view& member) {
  index = 0;
  for (std::string_view p : {"light."sv, "dirLight."sv, "spotLight."sv}) {
    if (name.starts_with(p)) {
      prefix = p;
      member = name.substr(p.size());
      return true;
    }
  }
  if (!name.starts_with("pointLights[")) return false;
  const std::size_t close = name.find("].", 12);
  if (close == std::string_view::npos) return false;
  const auto [end, ec] = std::from_chars(name.data() + 12, name.data() + close, index);
  if (ec != std::errc() || end != name.data() + close || index < 0) return false;
  prefix = "pointLights[].";
  member = name.substr(close + 2);
  return true;
}

/// The scene light a LearnOpenGL light struct takes; -1 when the scene has none for it.
int learnopengl_light_index(std::string_view prefix, int index, const Frame& f) {
  if (prefix == "light.") return f.lights.empty() ? -1 : 0;
  int points = 0;
  for (std::size_t i = 0; i < f.lights.size(); ++i) {
    const LightKind k = f.lights[i].kind;
    if (prefix == "dirLight." && k == LightKind::parallel) return static_cast<int>(i);
    if (prefix == "spotLight." && k == LightKind::spot) return static_cast<int>(i);
    if (prefix == "pointLights[]." && k == LightKind::point && points++ == index)
      return static_cast<int>(i);
  }
  return -1;
}

PresetValue learnopengl_member(std::string_view prefix, std::string_view member, int li,
                               const GlslType& t, const DrawInputs& d) {
  if (prefix == "dirLight." && member != "direction" && member != "ambient" &&
      member != "diffuse" && member != "specular")
    return {};
  const bool present = li >= 0;
  const std::size_t i = static_cast<std::size_t>(std::max(li, 0));
  const EyeLight none;
  const EyeLight& l = present ? d.frame->lights[i] : none;
  std::vector<double> v;
  if (member == "position")
    return result(
        push_position(v, t, present ? world_position(d, i) : glm::dvec4(0.0, 0.0, 0.0, 1.0)), v,
        "vec3 or vec4");
  if (member == "direction" && prefix != "pointLights[].") {
    glm::dvec3 direction(0.0, 0.0, -1.0);
    if (present && l.kind == LightKind::parallel) direction = -glm::dvec3(world_position(d, i));
    if (present && l.kind == LightKind::spot) direction = world_spot_axis(d, i);
    if (present && l.kind == LightKind::point) direction = glm::dvec3(0.0);
    return result(push_vec3(v, t, direction), v, kVec3);
  }
  const double alpha = present ? 1.0 : 0.0;
  if (member == "ambient")
    return result(push_colour(v, t, l.ambient * alpha, alpha), v, "vec3 or vec4");
  if (member == "diffuse")
    return result(push_colour(v, t, l.diffuse * alpha, alpha), v, "vec3 or vec4");
  if (member == "specular")
    return result(push_colour(v, t, l.specular * alpha, alpha), v, "vec3 or vec4");
  const glm::dvec3 c =
      present && l.kind != LightKind::parallel ? l.attenuation : glm::dvec3(1.0, 0.0, 0.0);
  if (member == "constant") return result(push_scalar(v, t, c.x), v, kScalar);
  if (member == "linear") return result(push_scalar(v, t, c.y), v, kScalar);
  if (member == "quadratic") return result(push_scalar(v, t, c.z), v, kScalar);
  if (member == "cutOff" && prefix != "pointLights[]." && prefix != "dirLight.")
    return result(push_scalar(v, t, present && l.kind == LightKind::spot ? l.cos_cutoff : -1.0), v,
                  kScalar);
  return {};
}

PresetValue learnopengl(std::string_view name, const GlslType& t, const DrawInputs& d) {
  const EyeObject& o = *d.object;
  const Material& m = *o.material;
  std::vector<double> v;
  if (name == "model") return result(push_matrix(v, t, o.object->model), v, kMatrix);
  if (name == "view") return result(push_matrix(v, t, d.frame->view), v, kMatrix);
  if (name == "projection") return result(push_matrix(v, t, d.frame->projection), v, kMatrix);
  if (name == "viewPos")
    return result(push_position(v, t, glm::dvec4(d.scene->camera.eye, 1.0)), v, "vec3 or vec4");
  const bool lit = !d.frame->lights.empty();
  if (name == "lightPos")
    return result(push_position(v, t, lit ? world_position(d, 0) : glm::dvec4(0.0)), v,
                  "vec3 or vec4");
  if (name == "lightColor")
    return result(
        push_colour(v, t, lit ? d.frame->lights[0].diffuse : glm::dvec3(0.0), lit ? 1.0 : 0.0), v,
        "vec3 or vec4");
  if (name == "objectColor")
    return result(push_colour(v, t, glm::dvec3(m.diffuse), m.diffuse.a), v, "vec3 or vec4");
  if (name == "material.ambient")
    return result(push_colour(v, t, m.ambient, 1.0), v, "vec3 or vec4");
  if (name == "material.diffuse")
    return result(push_colour(v, t, glm::dvec3(m.diffuse), m.diffuse.a), v, "vec3 or vec4");
  if (name == "material.specular")
    return result(push_colour(v, t, m.specular, 1.0), v, "vec3 or vec4");
  if (name == "material.emission")
    return result(push_colour(v, t, m.emission, 1.0), v, "vec3 or vec4");
  if (name == "material.shininess") return result(push_scalar(v, t, m.shininess), v, kScalar);
  std::string_view prefix, member;
  int index = 0;
  if (!learnopengl_light(name, prefix, index, member)) return {};
  return learnopengl_member(prefix, member, learnopengl_light_index(prefix, index, *d.frame), t, d);
}

}  // namespace

PresetValue preset_value(const DeclaredUniform& u, const DrawInputs& d) {
  // Samplers named like a preset's colour (LearnOpenGL's lighting maps declare
  // material.diffuse a sampler2D) are the sampler code's, not an interface's.
  if (u.type.base == 'o') return {};
  PresetValue r;
  if (const std::string_view canonical = angel_canonical(u.name); !canonical.empty())
    r = angel(canonical, u.type, d);
  else
    r = learnopengl(u.name, u.type, d);
  if (r.known && u.array) r.value.reset();  // every preset name is a single value
  return r;
}

bool preset_takes_light_zero(std::string_view name) {
  const std::string_view canonical = angel_canonical(name);
  return canonical == "AmbientProduct" || canonical == "DiffuseProduct" ||
         canonical == "SpecularProduct" || canonical == "LightPosition" || name == "lightPos" ||
         name == "lightColor" || name.starts_with("light.");
}

std::string_view preset_unbound_reason(std::string_view name) {
  if (name == "light.outerCutOff" || name == "spotLight.outerCutOff")
    return "the built-in model's spot cone has a hard edge at cutOff and no outer cone for a "
           "soft one";
  return {};
}

std::vector<LightProduct> angel_light_products(const std::string& vertex,
                                               const std::string& fragment) {
  struct Matrix {
    std::string_view name, space, effect;
  };
  const Matrix matrices[] = {{"ModelView", "object", "moves the light with the object"},
                             {"modelViewMatrix", "object", "moves the light with the object"},
                             {"uModelViewMatrix", "object", "moves the light with the object"},
                             {"View", "world", "is not the light's eye-space position"}};
  std::vector<LightProduct> out;
  for (std::string_view light : {"LightPosition"sv, "lightPosition"sv, "uLightPosition"sv}) {
    for (const auto& [stage, source] : {std::pair{"vertex", &vertex}, {"fragment", &fragment}}) {
      if (source->find(light) == std::string::npos) continue;  // the common case: cheap
      for (const Matrix& m : matrices) {
        if (!multiplies(*source, m.name, light)) continue;
        const std::string l(light);
        out.push_back({l, "the " + std::string(stage) + " shader computes " + std::string(m.name) +
                              " * " + l + ", but " + l +
                              " is bound in eye space already (api/SHADERS.md, Angel's "
                              "interface): the product " +
                              std::string(m.effect) + "; give \"" + l + "\" in \"uniforms\", in " +
                              std::string(m.space) +
                              " space, if that is the application's convention"});
      }
    }
  }
  return out;
}

TypedLightRoom typed_light_room(const std::vector<DeclaredUniform>& uniforms) {
  TypedLightRoom room;
  for (const DeclaredUniform& u : uniforms) {
    std::string_view prefix, member;
    int index = 0;
    if (!learnopengl_light(u.name, prefix, index, member)) continue;
    if (prefix == "dirLight.") room.parallel = true;
    if (prefix == "spotLight.") room.spot = true;
    if (prefix == "pointLights[].") room.points = std::max(room.points, index + 1);
  }
  return room;
}

std::string lights_left_out(int capacity, const TypedLightRoom& room, const Frame& f) {
  const std::size_t lights = f.lights.size();
  if (!room.any()) {
    if (capacity <= 0 || lights <= static_cast<std::size_t>(capacity)) return {};
    return "the program takes " + std::to_string(capacity) +
           (capacity == 1 ? " light" : " lights") + " but the scene has " + std::to_string(lights) +
           "; the rest are left out";
  }
  std::vector<bool> taken(lights, false);
  for (std::size_t i = 0; i < lights && i < static_cast<std::size_t>(std::max(capacity, 0)); ++i)
    taken[i] = true;
  bool parallel_taken = false, spot_taken = false;
  int points_taken = 0;
  for (std::size_t i = 0; i < lights; ++i) {
    const LightKind k = f.lights[i].kind;
    if (k == LightKind::parallel && room.parallel && !parallel_taken)
      taken[i] = parallel_taken = true;
    if (k == LightKind::spot && room.spot && !spot_taken) taken[i] = spot_taken = true;
    if (k == LightKind::point && points_taken < room.points) {
      taken[i] = true;
      ++points_taken;
    }
  }
  std::vector<std::string> left;
  for (std::size_t i = 0; i < lights; ++i)
    if (!taken[i]) left.push_back(std::to_string(i));
  if (left.empty()) return {};
  std::vector<std::string> parts;
  if (room.parallel) parts.push_back("one parallel light (dirLight)");
  if (room.points > 0)
    parts.push_back(std::to_string(room.points) +
                    (room.points == 1 ? " point light" : " point lights") + " (pointLights)");
  if (room.spot) parts.push_back("one spot light (spotLight)");
  const auto listed = [](const std::vector<std::string>& items, const char* last) {
    std::string out;
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (i > 0) out += i + 1 == items.size() ? std::string(" ") + last + " " : ", ";
      out += items[i];
    }
    return out;
  };
  return "the program takes " + listed(parts, "and") + "; the scene's " +
         (left.size() == 1 ? "light " : "lights ") + listed(left, "and") +
         " (counted from 0 in the request's order) " + (left.size() == 1 ? "is" : "are") +
         " left out";
}

}  // namespace shadepipe::detail
