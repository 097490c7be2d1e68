// "shaders" and the compare op's fields, JSON -> scene model (request_shaders.hpp).
//
// As in request.cpp, the readers throw a private Failure that parse_custom_fields turns into
// its Error; nothing escapes this file. Uniform values are flattened here (nested arrays to
// one list of numbers, objects and arrays of objects to dotted and indexed GLSL names) but
// checked against their declared types only by the renderer, which alone knows the program.
#include "protocol/request_shaders.hpp"

#include <cmath>
#include <string_view>
#include <utility>
#include <vector>

#include "protocol/json_text.hpp"
#include "protocol/request.hpp"

namespace shadepipe::server {

namespace {

using nlohmann::json;

struct Failure {
  Error error;
};

[[noreturn]] void invalid(std::string message, std::string path,
                          ErrorCode code = ErrorCode::invalid_request) {
  throw Failure{make_error(code, std::move(message), std::move(path))};
}

const json& object_at(const json& v, const std::string& path) {
  if (!v.is_object()) invalid("expected an object at " + path, path);
  return v;
}

void known_fields(const json& v, const std::string& path,
                  std::initializer_list<std::string_view> known) {
  for (const auto& [key, value] : v.items()) {
    bool ok = false;
    for (std::string_view k : known) ok = ok || key == k;
    if (ok) continue;
    std::string list;
    for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    invalid("unknown field \"" + key + "\" at " + path + "; known fields: " + list,
            pointer_append(path, key));
  }
}

double number_at(const json& v, const std::string& path) {
  if (!v.is_number()) invalid("expected a number at " + path, path);
  const double x = v.get<double>();
  if (!std::isfinite(x)) invalid(path + " is not a finite number", path);
  return x;
}

/// Segments "name", "name[3]", joined by "."; each name a GLSL identifier.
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
    x = number_at(v, path);
  } else {
    invalid("expected a number, a boolean or an array of them at " + path, path);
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

std::string source_at(const json& shaders, const char* stage, const std::string& path,
                      const RequestLimits& limits) {
  const std::string p = pointer_append(path, stage);
  const auto it = shaders.find(stage);
  if (it == shaders.end())
    invalid(
        path + " needs \"" + std::string(stage) + "\": the GLSL source of the " + stage + " stage",
        p);
  if (!it->is_string()) invalid("expected a string (GLSL source) at " + p, p);
  std::string s = it->get<std::string>();
  if (s.find_first_not_of(" \t\r\n") == std::string::npos) invalid(p + " is empty", p);
  if (s.size() > limits.max_shader_bytes)
    invalid(p + " is " + std::to_string(s.size()) + " bytes, over the limit of " +
                std::to_string(limits.max_shader_bytes) + " (the server's --max-shader-bytes)",
            p, ErrorCode::limit_exceeded);
  if (s.find('\0') != std::string::npos) invalid(p + " contains a NUL character", p);
  return s;
}

CustomShaders parse_shaders(const json& v, const std::string& path, const RequestLimits& limits) {
  object_at(v, path);
  known_fields(v, path, {"vertex", "fragment", "uniforms", "attributes"});
  CustomShaders s;
  s.path = path;
  s.vertex = source_at(v, "vertex", path, limits);
  s.fragment = source_at(v, "fragment", path, limits);
  if (const auto it = v.find("uniforms"); it != v.end()) {
    const std::string p = pointer_append(path, "uniforms");
    object_at(*it, p);
    for (const auto& [name, value] : it->items())
      read_uniform(name, value, pointer_append(p, name), s);
  }
  if (const auto it = v.find("attributes"); it != v.end()) {
    const std::string p = pointer_append(path, "attributes");
    object_at(*it, p);
    known_fields(*it, p, {"position", "normal"});
    for (const auto& [semantic, name] : it->items()) {
      const std::string q = pointer_append(p, semantic);
      if (!name.is_string()) invalid("expected an attribute name at " + q, q);
      const std::string n = name.get<std::string>();
      if (!valid_uniform_name(n) || n.find_first_of(".[") != std::string::npos ||
          n.starts_with("gl_"))
        invalid("\"" + n + "\" at " + q + " is not a GLSL attribute name", q);
      s.attributes[semantic == "position" ? VertexSemantic::position : VertexSemantic::normal] = n;
    }
    if (s.attribute(VertexSemantic::position) == s.attribute(VertexSemantic::normal))
      invalid("position and normal cannot both be fed to \"" +
                  s.attribute(VertexSemantic::position) + "\"",
              p);
  }
  return s;
}

CompareOptions parse_tolerance(const json& v, const std::string& path) {
  object_at(v, path);
  known_fields(
      v, path,
      {"fail", "fail_percent", "hard_fail", "warn", "warn_percent", "hard_warn", "shift", "alpha"});
  CompareOptions o;
  const auto read = [&](const char* key, double& target) {
    if (const auto it = v.find(key); it != v.end())
      target = number_at(*it, pointer_append(path, key));
  };
  read("fail", o.fail);
  read("fail_percent", o.fail_percent);
  read("hard_fail", o.hard_fail);
  read("warn", o.warn);
  read("warn_percent", o.warn_percent);
  read("hard_warn", o.hard_warn);
  if (const auto it = v.find("shift"); it != v.end()) {
    const std::string p = pointer_append(path, "shift");
    const double x = number_at(*it, p);
    if (std::floor(x) != x || x < 0 || x > kMaxShiftTolerance)
      invalid(
          p + " must be a whole number of pixels from 0 to " + std::to_string(kMaxShiftTolerance),
          p);
    o.shift_tolerance = static_cast<int>(x);
  }
  if (const auto it = v.find("alpha"); it != v.end()) {
    if (!it->is_boolean()) invalid("expected true or false at " + path + "/alpha", path + "/alpha");
    o.compare_alpha = it->get<bool>();
  }
  if (auto s = validate(o); !s) invalid(s.error().message, path + s.error().path);
  return o;
}

void strip_shaders(json& request) {
  request.erase("shaders");
  if (auto it = request.find("objects"); it != request.end() && it->is_array())
    for (json& o : *it)
      if (o.is_object()) o.erase("shaders");
}

}  // namespace

json reference_request(const json& j) {
  json ref = j;
  for (const char* key : {"id", "op", "reference", "tolerance", "heatmap", "reference_image"})
    ref.erase(key);
  if (const auto it = j.find("reference"); it != j.end())
    ref.merge_patch(*it);
  else
    strip_shaders(ref);
  return ref;
}

Status parse_custom_fields(const json& j, const RequestLimits& limits, Blobs blobs,
                           const ParseContext& context, Request& r) {
  try {
    if (const auto it = j.find("shaders"); it != j.end())
      r.scene.shaders = parse_shaders(*it, "/shaders", limits);
    if (const auto objects = j.find("objects"); objects != j.end() && objects->is_array()) {
      std::vector<std::optional<CustomShaders>> per_entry(objects->size());
      for (std::size_t i = 0; i < objects->size(); ++i) {
        const json& o = (*objects)[i];
        if (const auto it = o.find("shaders"); o.is_object() && it != o.end())
          per_entry[i] =
              parse_shaders(*it, pointer_append(pointer_append("/objects", i), "shaders"), limits);
      }
      // A glTF entry expands into several scene objects; each takes its entry's shaders.
      for (std::size_t k = 0; k < r.scene.objects.size(); ++k) {
        const std::size_t source = k < r.object_sources.size() ? r.object_sources[k] : k;
        if (source < per_entry.size() && per_entry[source])
          r.scene.objects[k].shaders = per_entry[source];
      }
    }
    if (r.op != Op::compare) {
      for (const char* key : kCompareFields)
        if (j.contains(key))
          invalid(std::string("\"") + key + "\" belongs to \"op\": \"compare\"",
                  std::string("/") + key);
      return Ok{};
    }
    CompareSpec spec;
    if (const auto it = j.find("tolerance"); it != j.end())
      spec.tolerance = parse_tolerance(*it, "/tolerance");
    if (const auto it = j.find("heatmap"); it != j.end()) {
      if (it->is_boolean()) {
        spec.heatmap = it->get<bool>();
      } else {
        object_at(*it, "/heatmap");
        known_fields(*it, "/heatmap", {"scale"});
        spec.heatmap = true;
        if (const auto s = it->find("scale"); s != it->end()) {
          spec.heatmap_scale = number_at(*s, "/heatmap/scale");
          if (!(spec.heatmap_scale > 0.0 && spec.heatmap_scale <= 1.0))
            invalid("/heatmap/scale must be in (0, 1], an error in [0, 1] units", "/heatmap/scale");
        }
      }
    }
    if (const auto it = j.find("reference_image"); it != j.end()) {
      if (!it->is_boolean())
        invalid("expected true or false at /reference_image", "/reference_image");
      spec.reference_image = it->get<bool>();
    }
    if (const auto it = j.find("reference"); it != j.end()) object_at(*it, "/reference");
    auto reference = parse_request(reference_request(j), limits, blobs, context);
    if (!reference) {
      Error e = reference.error();
      e.message =
          "the reference configuration (the request with \"reference\" applied): " + e.message;
      e.path = "/reference" + e.path;
      return e;
    }
    spec.reference = std::move(reference->scene);
    spec.reference_backend = reference->backend;
    r.compare = std::move(spec);
    return Ok{};
  } catch (Failure& f) {
    return std::move(f.error);
  }
}

}  // namespace shadepipe::server
