// The names of the documented interfaces (interface_names.hpp). The tables here are the
// lists of api/SHADERS.md; the values are computed in custom_interface.cpp (the lecture's and
// the modern set) and preset_interfaces.cpp (Angel's and LearnOpenGL's), and a unit test
// checks that every name listed here gets one.
#include "program/interface_names.hpp"

#include <algorithm>
#include <array>
#include <cctype>

namespace shadepipe::detail {

namespace {

using namespace std::string_view_literals;

constexpr std::array kLecture{"uscale"sv,
                              "urotate"sv,
                              "utranslate"sv,
                              "light_position"sv,
                              "light_ambient"sv,
                              "light_diffuse"sv,
                              "light_specular"sv,
                              "light_att"sv,
                              "light_spot_direction"sv,
                              "light_count"sv,
                              "material_ambient"sv,
                              "material_diffuse"sv,
                              "material_specular"sv,
                              "material_emission"sv,
                              "material_shininess"sv,
                              "global_ambient"sv};
constexpr std::array kShared{"uView"sv, "uProjection"sv};
constexpr std::array kModern{"uModel"sv,
                             "uModelView"sv,
                             "uModelViewProjection"sv,
                             "uNormalMatrix"sv,
                             "uCameraPosition"sv,
                             "uViewportSize"sv,
                             "uGlobalAmbient"sv,
                             "uLightCount"sv,
                             "uMaterial.ambient"sv,
                             "uMaterial.diffuse"sv,
                             "uMaterial.specular"sv,
                             "uMaterial.emission"sv,
                             "uMaterial.shininess"sv};
constexpr std::array kModernLightMembers{"position"sv,      "ambient"sv,     "diffuse"sv,
                                         "specular"sv,      "attenuation"sv, "spotDirection"sv,
                                         "spotCosCutoff"sv, "spotExponent"sv};
constexpr std::array kAngel{"ModelView"sv,
                            "Projection"sv,
                            "Model"sv,
                            "View"sv,
                            "NormalMatrix"sv,
                            "AmbientProduct"sv,
                            "DiffuseProduct"sv,
                            "SpecularProduct"sv,
                            "LightPosition"sv,
                            "Shininess"sv,
                            "modelViewMatrix"sv,
                            "projectionMatrix"sv,
                            "normalMatrix"sv,
                            "ambientProduct"sv,
                            "diffuseProduct"sv,
                            "specularProduct"sv,
                            "lightPosition"sv,
                            "shininess"sv,
                            "uModelViewMatrix"sv,
                            "uProjectionMatrix"sv,
                            "uAmbientProduct"sv,
                            "uDiffuseProduct"sv,
                            "uSpecularProduct"sv,
                            "uLightPosition"sv,
                            "uShininess"sv};
constexpr std::array kLearnOpenGL{"model"sv,
                                  "view"sv,
                                  "projection"sv,
                                  "viewPos"sv,
                                  "lightPos"sv,
                                  "lightColor"sv,
                                  "objectColor"sv,
                                  "material.ambient"sv,
                                  "material.diffuse"sv,
                                  "material.specular"sv,
                                  "material.shininess"sv,
                                  "material.emission"sv};
/// LearnOpenGL's light structs and the members each takes.
constexpr std::array kLearnOpenGLLights{"light."sv, "dirLight."sv, "pointLights[]."sv,
                                        "spotLight."sv};
constexpr std::array kLearnOpenGLLightMembers{"position"sv, "direction"sv, "ambient"sv,
                                              "diffuse"sv,  "specular"sv,  "constant"sv,
                                              "linear"sv,   "quadratic"sv, "cutOff"sv};

template <std::size_t N>
bool in(const std::array<std::string_view, N>& table, std::string_view name) {
  return std::find(table.begin(), table.end(), name) != table.end();
}

/// "prefix" + a member of `members`, `name` with its indices taken out.
template <std::size_t N>
bool struct_member(std::string_view plain, std::string_view prefix,
                   const std::array<std::string_view, N>& members) {
  return plain.starts_with(prefix) && in(members, plain.substr(prefix.size()));
}

bool learnopengl_light_member(std::string_view plain) {
  if (plain.starts_with("dirLight."))
    for (std::string_view m : {"direction"sv, "ambient"sv, "diffuse"sv, "specular"sv})
      if (plain.substr(9) == m) return true;
  if (plain.starts_with("pointLights[]."))
    return struct_member(plain, "pointLights[].", kLearnOpenGLLightMembers) &&
           !plain.ends_with(".direction") && !plain.ends_with(".cutOff");
  return struct_member(plain, "light.", kLearnOpenGLLightMembers) ||
         struct_member(plain, "spotLight.", kLearnOpenGLLightMembers);
}

constexpr std::array kPosition{AttributeName{"aPosition", std::nullopt},
                               AttributeName{"vPosition", Interface::angel},
                               AttributeName{"aPos", Interface::learnopengl}};
constexpr std::array kNormal{AttributeName{"aNormal", std::nullopt},
                             AttributeName{"vNormal", Interface::angel}};
constexpr std::array kColor{AttributeName{"aColor", std::nullopt},
                            AttributeName{"vColor", Interface::angel}};
constexpr std::array kTexcoord{AttributeName{"aTexCoord", std::nullopt},
                               AttributeName{"vTexCoord", Interface::angel},
                               AttributeName{"aTexCoords", Interface::learnopengl}};

std::vector<std::string> all_uniform_names() {
  std::vector<std::string> out;
  const auto add = [&](auto const& table) { out.insert(out.end(), table.begin(), table.end()); };
  add(kLecture);
  add(kShared);
  add(kModern);
  for (std::string_view m : kModernLightMembers) {
    out.push_back("uLights[]." + std::string(m));
    out.push_back("uLight." + std::string(m));
  }
  add(kAngel);
  add(kLearnOpenGL);
  for (std::string_view prefix : kLearnOpenGLLights)
    for (std::string_view m : kLearnOpenGLLightMembers) {
      const std::string name = std::string(prefix) + std::string(m);
      if (learnopengl_light_member(name)) out.push_back(name);
    }
  return out;
}

}  // namespace

std::string_view interface_name(Interface interface) {
  switch (interface) {
    case Interface::lecture:
      return "lecture";
    case Interface::modern:
      return "modern";
    case Interface::angel:
      return "angel";
    case Interface::learnopengl:
      return "learnopengl";
  }
  return "lecture";
}

std::string without_indices(std::string_view name) {
  std::string out;
  for (std::size_t i = 0; i < name.size(); ++i) {
    out.push_back(name[i]);
    if (name[i] != '[') continue;
    while (i + 1 < name.size() && std::isdigit(static_cast<unsigned char>(name[i + 1]))) ++i;
  }
  return out;
}

std::string with_indices(std::string_view pattern, std::string_view indexed) {
  std::vector<std::string> indices;
  for (std::size_t i = 0; i < indexed.size(); ++i) {
    if (indexed[i] != '[') continue;
    const std::size_t close = indexed.find(']', i);
    if (close == std::string_view::npos) break;
    indices.emplace_back(indexed.substr(i + 1, close - i - 1));
    i = close;
  }
  std::string out;
  std::size_t next = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    out.push_back(pattern[i]);
    if (pattern.substr(i, 2) == "[]") out += next < indices.size() ? indices[next++] : "0";
  }
  return out;
}

std::optional<Interface> uniform_interface(std::string_view name, bool* shared) {
  if (shared != nullptr) *shared = false;
  const std::string plain = without_indices(name);
  if (in(kLecture, plain)) return Interface::lecture;
  if (in(kShared, plain)) {
    if (shared != nullptr) *shared = true;
    return Interface::modern;
  }
  if (in(kModern, plain) || struct_member(plain, "uLights[].", kModernLightMembers) ||
      struct_member(plain, "uLight.", kModernLightMembers))
    return Interface::modern;
  if (in(kAngel, plain)) return Interface::angel;
  if (in(kLearnOpenGL, plain) || learnopengl_light_member(plain)) return Interface::learnopengl;
  return std::nullopt;
}

std::vector<Interface> detect_interfaces(const std::vector<DeclaredUniform>& uniforms,
                                         std::span<const Interface> attribute_interfaces) {
  bool found[4] = {};
  bool shared_only_modern = false;
  for (Interface i : attribute_interfaces) found[static_cast<int>(i)] = true;
  for (const DeclaredUniform& u : uniforms) {
    if (u.type.base == 'o') continue;
    bool shared = false;
    const auto owner = uniform_interface(u.name, &shared);
    if (!owner) continue;
    if (shared) {
      shared_only_modern = true;
      continue;
    }
    found[static_cast<int>(*owner)] = true;
  }
  if (shared_only_modern && !found[static_cast<int>(Interface::lecture)])
    found[static_cast<int>(Interface::modern)] = true;
  std::vector<Interface> out;
  for (Interface i :
       {Interface::lecture, Interface::modern, Interface::angel, Interface::learnopengl})
    if (found[static_cast<int>(i)]) out.push_back(i);
  return out;
}

void add_interface_names(std::vector<std::string>& names, std::span<const Interface> found) {
  std::vector<std::string> wanted;
  for (Interface i :
       {Interface::lecture, Interface::modern, Interface::angel, Interface::learnopengl}) {
    const std::string n(interface_name(i));
    const bool here = std::find(found.begin(), found.end(), i) != found.end();
    if (here || std::find(names.begin(), names.end(), n) != names.end()) wanted.push_back(n);
  }
  if (found.empty() || std::find(names.begin(), names.end(), "none") != names.end())
    wanted.emplace_back("none");
  names = std::move(wanted);
}

std::span<const AttributeName> attribute_names(VertexSemantic semantic) {
  switch (semantic) {
    case VertexSemantic::position:
      return kPosition;
    case VertexSemantic::normal:
      return kNormal;
    case VertexSemantic::color:
      return kColor;
    case VertexSemantic::texcoord:
      return kTexcoord;
  }
  return kPosition;
}

std::span<const std::string> interface_uniform_names() {
  static const std::vector<std::string> names = all_uniform_names();
  return names;
}

}  // namespace shadepipe::detail
