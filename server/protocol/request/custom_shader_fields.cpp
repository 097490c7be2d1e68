// "shaders", JSON -> CustomShaders (custom_shader_fields.hpp).
//
// These readers word their refusals plainly (json_reader::kPlainWording: "expected an object
// at /shaders", no hints), as they always have. Uniform values are flattened here (nested
// arrays to one list of numbers, objects and arrays of objects to dotted and indexed GLSL
// names) but checked against their declared types only by the renderer, which alone knows
// the program.
#include "protocol/request/custom_shader_fields.hpp"

#include <array>
#include <cctype>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <shadepipe/json/reader.hpp>

namespace shadepipe::server::request_detail {

namespace {

using json_reader::Field;
using json_reader::Fields;
using json_reader::invalid;
using json_reader::kPlainWording;
using json_reader::plain_field;
using json_reader::wrong_type;
using nlohmann::json;
using namespace std::string_view_literals;

constexpr std::array kShaderFields{"vertex"sv, "fragment"sv, "uniforms"sv, "attributes"sv};
constexpr std::array kAttributeFields{"position"sv, "normal"sv, "color"sv, "texcoord"sv};
constexpr std::array kSemantics{VertexSemantic::position, VertexSemantic::normal,
                                VertexSemantic::color, VertexSemantic::texcoord};

}  // namespace

bool valid_uniform_name(std::string_view s) {
  if (s.empty()) return false;
  std::size_t i = 0;
  while (i < s.size()) {
    if (!(std::isalpha(static_cast<unsigned char>(s[i])) || s[i] == '_')) return false;
    while (i < s.size() && (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_')) ++i;
    while (i < s.size() && s[i] == '[') {
      const std::size_t close = s.find(']', i);
      if (close == std::string_view::npos || close == i + 1) return false;
      for (std::size_t k = i + 1; k < close; ++k)
        if (!std::isdigit(static_cast<unsigned char>(s[k]))) return false;
      i = close + 1;
    }
    if (i == s.size()) return true;
    if (s[i] != '.') return false;
    ++i;
    if (i == s.size()) return false;
  }
  return true;
}

namespace {

/// Collects the leaves of a numeric or boolean (possibly nested) array.
void flatten(const json& v, const std::string& path, UniformValue& out, bool& first) {
  if (v.is_array()) {
    if (v.empty()) invalid(path + " is an empty array", path);
    for (std::size_t i = 0; i < v.size(); ++i) flatten(v[i], pointer_append(path, i), out, first);
    return;
  }
  UniformValue::Kind kind;
  double x = 0.0;
  if (v.is_boolean()) {
    kind = UniformValue::Kind::boolean;
    x = v.get<bool>() ? 1.0 : 0.0;
  } else if (v.is_number()) {
    kind = UniformValue::Kind::number;
    x = json_reader::number(plain_field(v, path));
  } else {
    wrong_type(plain_field(v, path), "a number, a boolean or an array of them");
  }
  if (first) {
    out.kind = kind;
    first = false;
  } else if (kind != out.kind) {
    invalid(path + " mixes numbers and booleans in one uniform value", path);
  }
  out.values.push_back(x);
}

bool array_of_objects(const json& v) {
  return v.is_array() && !v.empty() && v.front().is_object();
}

/// One "uniforms" entry: a value, or an object (struct) / array of objects (struct array)
/// whose members become "name.member" / "name[i].member".
void read_uniform(const std::string& name, const json& v, const std::string& path,
                  CustomShaders& out) {
  if (v.is_object()) {
    if (v.empty()) invalid(path + " is an empty object", path);
    for (const auto& [key, member] : v.items())
      read_uniform(name + "." + key, member, pointer_append(path, key), out);
    return;
  }
  if (array_of_objects(v)) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_object())
        invalid("expected an object at " + pointer_append(path, i) +
                    " (the array's first element is a struct)",
                pointer_append(path, i));
      read_uniform(name + "[" + std::to_string(i) + "]", v[i], pointer_append(path, i), out);
    }
    return;
  }
  if (!valid_uniform_name(name))
    invalid("\"" + name + "\" at " + path +
                " is not a GLSL uniform name (identifiers, with [index] and .member)",
            path);
  if (name.starts_with("gl_")) invalid("uniforms named gl_... are GLSL built-ins", path);
  UniformValue value;
  bool first = true;
  flatten(v, path, value, first);
  if (!out.uniforms.emplace(name, std::move(value)).second)
    invalid("uniform \"" + name + "\" at " + path + " is given twice", path);
}

std::string source_at(const Fields& shaders, const char* stage, const std::string& path,
                      std::size_t max_shader_bytes) {
  const std::string p = pointer_append(path, stage);
  const Field f = shaders[stage];
  if (!f)
    invalid(
        path + " needs \"" + std::string(stage) + "\": the GLSL source of the " + stage + " stage",
        p);
  if (!f->is_string()) wrong_type(f, "a string (GLSL source)");
  std::string s = f->get<std::string>();
  if (s.find_first_not_of(" \t\r\n") == std::string::npos) invalid(p + " is empty", p);
  if (s.size() > max_shader_bytes)
    json_reader::fail(ErrorCode::limit_exceeded,
                      p + " is " + std::to_string(s.size()) + " bytes, over the limit of " +
                          std::to_string(max_shader_bytes) + " (the server's --max-shader-bytes)",
                      p);
  if (s.find('\0') != std::string::npos) invalid(p + " contains a NUL character", p);
  return s;
}

CustomShaders parse_shaders(const Field& f, std::size_t max_shader_bytes) {
  const Fields in(f, kShaderFields);
  CustomShaders s;
  s.path = f.path;
  s.vertex = source_at(in, "vertex", f.path, max_shader_bytes);
  s.fragment = source_at(in, "fragment", f.path, max_shader_bytes);
  if (const Field uniforms = in["uniforms"]) {
    json_reader::expect_object(uniforms);
    for (const auto& [name, value] : uniforms->items())
      read_uniform(name, value, pointer_append(uniforms.path, name), s);
  }
  if (const Field attributes = in["attributes"]) {
    const Fields names(attributes, kAttributeFields);
    for (const auto& [semantic, name] : attributes->items()) {
      const Field q = names[semantic];
      if (!name.is_string()) wrong_type(q, "an attribute name");
      const std::string n = name.get<std::string>();
      if (!valid_uniform_name(n) || n.find_first_of(".[") != std::string::npos ||
          n.starts_with("gl_"))
        invalid("\"" + n + "\" at " + q.path + " is not a GLSL attribute name", q.path);
      for (std::size_t k = 0; k < kAttributeFields.size(); ++k)
        if (semantic == kAttributeFields[k]) s.attributes[kSemantics[k]] = n;
    }
    // Every semantic is fed to a name of its own (the defaults included).
    for (std::size_t a = 0; a < kSemantics.size(); ++a)
      for (std::size_t b = a + 1; b < kSemantics.size(); ++b)
        if (s.attribute(kSemantics[a]) == s.attribute(kSemantics[b]))
          invalid(std::string(kAttributeFields[a]) + " and " + std::string(kAttributeFields[b]) +
                      " cannot both be fed to \"" + s.attribute(kSemantics[a]) + "\"",
                  attributes.path);
  }
  return s;
}

}  // namespace

void read_custom_shaders(const json& j, std::size_t max_shader_bytes,
                         std::span<const std::size_t> object_sources, Scene& scene) {
  if (const auto it = j.find("shaders"); it != j.end())
    scene.shaders = parse_shaders(plain_field(*it, "/shaders"), max_shader_bytes);
  const auto objects = j.find("objects");
  if (objects == j.end() || !objects->is_array()) return;
  std::vector<std::optional<CustomShaders>> per_entry(objects->size());
  for (std::size_t i = 0; i < objects->size(); ++i) {
    const json& o = (*objects)[i];
    if (const auto it = o.find("shaders"); o.is_object() && it != o.end())
      per_entry[i] =
          parse_shaders(plain_field(*it, pointer_append(pointer_append("/objects", i), "shaders")),
                        max_shader_bytes);
  }
  // A glTF entry expands into several scene objects; each takes its entry's shaders.
  for (std::size_t k = 0; k < scene.objects.size(); ++k) {
    const std::size_t source = k < object_sources.size() ? object_sources[k] : k;
    if (source < per_entry.size() && per_entry[source])
      scene.objects[k].shaders = per_entry[source];
  }
}

}  // namespace shadepipe::server::request_detail
