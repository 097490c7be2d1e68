// Request JSON -> Request, field by field.
//
// The mapping is a recursive descent over the request with ~150 places where a value can be
// rejected. Rather than thread a Result through each of them, the readers below throw a
// private RequestFailure that parse_request catches and returns as its Error; nothing
// escapes this file. Every reader receives the JSON pointer of the value it reads, so each
// Error names the exact field; pointers of array elements are only built on failure, which
// keeps large inline meshes cheap.
//
// Order matters in four places: glTF assets are loaded first (they bring materials, lights
// and cameras that the request may override or choose by name), materials are read before
// objects (objects name them), objects before lights (a light may move with a named
// object), and the triangle limit is checked once every mesh is known.
#include "protocol/request.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <memory>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include <shadepipe/gltf.hpp>
#include <shadepipe/mesh.hpp>

#include "protocol/json_text.hpp"

namespace shadepipe::server {

PngOptions png_options(const OutputOptions& output) {
  PngOptions options;
  options.compression = output.compression;
  options.filter = output.filter;
  return options;
}

nlohmann::json request_id(const nlohmann::json& j) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find("id");
  if (it == j.end() || !(it->is_string() || it->is_number())) return nullptr;
  return *it;
}

namespace {

using nlohmann::json;
using namespace std::string_view_literals;

struct RequestFailure {
  Error error;
};

[[noreturn]] void fail(ErrorCode code, std::string message, std::string path) {
  throw RequestFailure{make_error(code, std::move(message), std::move(path))};
}

[[noreturn]] void invalid(std::string message, std::string path) {
  fail(ErrorCode::invalid_request, std::move(message), std::move(path));
}

/// A pointer for messages: the root pointer "" reads badly.
std::string where(const std::string& path) {
  return path.empty() ? "the top level" : path;
}

std::string_view type_name(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "a number";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    case json::value_t::binary:
    case json::value_t::discarded:
      break;
  }
  return "binary data";
}

/// `s` as a JSON string for messages; past 100 bytes cut (at a UTF-8 boundary) and marked.
std::string in_quotes(std::string_view s) {
  constexpr std::size_t kShown = 100;
  // Replace, not throw, on invalid UTF-8: a json built in C++ need not have come from text.
  const auto dump = [](std::string_view t) {
    return json(t).dump(-1, ' ', false, json::error_handler_t::replace);
  };
  if (s.size() <= kShown) return dump(s);
  std::size_t cut = kShown;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return dump(s.substr(0, cut)) + "...";
}

/// `"a", "b" or "c"`
std::string quoted_list(std::span<const std::string_view> names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? " or " : ", ";
    out += in_quotes(names[i]);
  }
  return out;
}

/// Edit distance with adjacent transpositions (optimal string alignment): "shineness" is 1
/// from "shininess", "widht" 1 from "width".
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size();
  const std::size_t m = b.size();
  std::vector<std::size_t> d((n + 1) * (m + 1));
  const auto at = [&](std::size_t i, std::size_t k) -> std::size_t& { return d[i * (m + 1) + k]; };
  for (std::size_t i = 0; i <= n; ++i) at(i, 0) = i;
  for (std::size_t k = 0; k <= m; ++k) at(0, k) = k;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t k = 1; k <= m; ++k) {
      const std::size_t cost = a[i - 1] == b[k - 1] ? 0 : 1;
      at(i, k) = std::min({at(i - 1, k) + 1, at(i, k - 1) + 1, at(i - 1, k - 1) + cost});
      if (i > 1 && k > 1 && a[i - 1] == b[k - 2] && a[i - 2] == b[k - 1])
        at(i, k) = std::min(at(i, k), at(i - 2, k - 2) + 1);
    }
  }
  return at(n, m);
}

/// "; did you mean "x"?" for the candidate closest to `word` within edit distance 2, or "".
std::string did_you_mean(std::string_view word, std::span<const std::string_view> candidates) {
  std::string_view best;
  std::size_t best_distance = 3;
  for (const std::string_view c : candidates) {
    // Lengths alone rule out most candidates, and keep a huge key from costing n * m.
    if (std::max(word.size(), c.size()) - std::min(word.size(), c.size()) >= best_distance)
      continue;
    const std::size_t dist = edit_distance(word, c);
    if (dist < best_distance && dist < std::max(word.size(), c.size())) {
      best = c;
      best_distance = dist;
    }
  }
  return best.empty() ? std::string() : "; did you mean " + in_quotes(best) + "?";
}

/// One value of the request and its JSON pointer.
struct Field {
  const json* value = nullptr;
  std::string path;

  explicit operator bool() const { return value != nullptr; }
  const json& operator*() const { return *value; }
  const json* operator->() const { return value; }
  Field element(std::size_t i) const { return Field{&(*value)[i], pointer_append(path, i)}; }
  std::string dump() const { return value->dump(); }
};

[[noreturn]] void wrong_type(const Field& f, std::string_view expected) {
  invalid("expected " + std::string(expected) + " at " + where(f.path) + ", got " +
              std::string(type_name(*f)),
          f.path);
}

/// A JSON object whose fields must all be among `known`; reading a field that is absent
/// gives an empty Field.
class Fields {
 public:
  Fields(const Field& f, std::span<const std::string_view> known) : object_(f) {
    if (!f->is_object()) wrong_type(f, "an object");
    for (const auto& [key, value] : f->items()) {
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      std::string message = "unknown field " + in_quotes(key) + " at " + where(f.path);
      const std::string hint = did_you_mean(key, known);
      if (!hint.empty()) {
        message += hint;
      } else {
        message += "; known fields: ";
        for (std::size_t i = 0; i < known.size(); ++i) {
          if (i > 0) message += ", ";
          message += known[i];
        }
      }
      invalid(std::move(message), pointer_append(f.path, key));
    }
  }

  Field operator[](std::string_view key) const {
    const auto it = object_->find(key);
    if (it == object_->end()) return Field{nullptr, {}};
    return Field{&*it, pointer_append(object_.path, key)};
  }

  bool has(std::string_view key) const { return object_->contains(key); }

 private:
  Field object_;
};

// ---- scalars -------------------------------------------------------------------------

/// Shortest text that reads back as `x`; integral values without a trailing ".0".
std::string format_number(double x) {
  if (std::abs(x) < 1e15 && std::floor(x) == x) return std::to_string(static_cast<std::int64_t>(x));
  return json(x).dump();
}

double number(const Field& f) {
  if (!f->is_number()) wrong_type(f, "a number");
  const double x = f->get<double>();
  if (!std::isfinite(x)) invalid(f.path + " is not a finite number", f.path);
  return x;
}

double positive(const Field& f) {
  const double x = number(f);
  if (!(x > 0.0)) invalid(f.path + " must be greater than 0, got " + f.dump(), f.path);
  return x;
}

double non_negative(const Field& f) {
  const double x = number(f);
  if (!(x >= 0.0)) invalid(f.path + " must be non-negative, got " + f.dump(), f.path);
  return x;
}

/// An integral number (64.0 is fine, 64.5 is not); values past the int64 range clamp to it,
/// which every range check below rejects.
std::int64_t integer(const Field& f) {
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  if (f->is_number_unsigned()) {
    const auto u = f->get<std::uint64_t>();
    return u > static_cast<std::uint64_t>(kMax) ? kMax : static_cast<std::int64_t>(u);
  }
  if (f->is_number_integer()) return f->get<std::int64_t>();
  if (!f->is_number()) wrong_type(f, "an integer");
  const double x = number(f);
  if (std::floor(x) != x) invalid("expected an integer at " + f.path + ", got " + f.dump(), f.path);
  if (x >= 9.2e18) return kMax;
  if (x <= -9.2e18) return -kMax;
  return static_cast<std::int64_t>(x);
}

int integer_in(const Field& f, std::int64_t lo, std::int64_t hi) {
  const std::int64_t x = integer(f);
  if (x < lo || x > hi) {
    invalid(f.path + " must be between " + std::to_string(lo) + " and " + std::to_string(hi) +
                ", got " + f.dump(),
            f.path);
  }
  return static_cast<int>(x);
}

std::string text(const Field& f) {
  if (!f->is_string()) wrong_type(f, "a string");
  return f->get<std::string>();
}

bool boolean(const Field& f) {
  if (!f->is_boolean()) wrong_type(f, "true or false");
  return f->get<bool>();
}

template <class E>
struct Choice {
  std::string_view name;
  E value;
};

/// A string naming one of `choices`; `what` names the kind in messages ("shading").
template <class E, std::size_t N>
E choice(const Field& f, std::string_view what, const std::array<Choice<E>, N>& choices) {
  const std::string s = text(f);
  std::array<std::string_view, N> names;
  for (std::size_t i = 0; i < N; ++i) {
    if (choices[i].name == s) return choices[i].value;
    names[i] = choices[i].name;
  }
  invalid("unknown " + std::string(what) + " " + in_quotes(s) + " at " + f.path + " (expected " +
              quoted_list(names) + ")" + did_you_mean(s, names),
          f.path);
}

// ---- arrays --------------------------------------------------------------------------

std::string count_text(std::size_t lo, std::size_t hi) {
  if (lo == hi) return std::to_string(lo);
  if (hi == lo + 1) return std::to_string(lo) + " or " + std::to_string(hi);
  return std::to_string(lo) + " to " + std::to_string(hi);
}

/// An array of lo..hi finite numbers.
std::vector<double> numbers(const Field& f, std::size_t lo, std::size_t hi) {
  const std::string expected = "an array of " + count_text(lo, hi) + " numbers";
  if (!f->is_array()) wrong_type(f, expected);
  const std::size_t n = f->size();
  if (n < lo || n > hi) {
    invalid("expected " + expected + " at " + f.path + ", got " + std::to_string(n), f.path);
  }
  std::vector<double> out;
  out.reserve(n);
  for (const json& v : *f) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) number(f.element(out.size()));
    out.push_back(v.get<double>());
  }
  return out;
}

/// Any number of finite numbers (mesh arrays).
std::vector<double> number_array(const Field& f) {
  if (!f->is_array()) wrong_type(f, "an array of numbers");
  return numbers(f, 0, f->size());
}

glm::dvec3 vec3(const Field& f) {
  const auto v = numbers(f, 3, 3);
  return {v[0], v[1], v[2]};
}

/// A 3-vector that must not be zero (directions, axes).
glm::dvec3 direction(const Field& f) {
  const glm::dvec3 v = vec3(f);
  if (v == glm::dvec3(0.0)) invalid(f.path + " must not be the zero vector", f.path);
  return v;
}

void check_non_negative(const Field& f, const std::vector<double>& v) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] < 0.0) {
      const std::string path = pointer_append(f.path, i);
      invalid(path + " must be non-negative, got " + format_number(v[i]), path);
    }
  }
}

/// RGB, each component >= 0 (no upper bound: lights may be brighter than 1).
glm::dvec3 colour3(const Field& f) {
  const auto v = numbers(f, 3, 3);
  check_non_negative(f, v);
  return {v[0], v[1], v[2]};
}

/// RGB or RGBA; alpha in [0, 1], 1 when absent.
glm::dvec4 colour34(const Field& f) {
  const auto v = numbers(f, 3, 4);
  check_non_negative(f, v);
  if (v.size() == 4 && v[3] > 1.0) {
    const std::string path = pointer_append(f.path, 3);
    invalid(path + " (alpha) must be in [0, 1], got " + format_number(v[3]), path);
  }
  return {v[0], v[1], v[2], v.size() == 4 ? v[3] : 1.0};
}

// ---- field tables --------------------------------------------------------------------

constexpr std::array kRequestFields{
    "id"sv,         "op"sv,        "width"sv,          "height"sv,         "background"sv,
    "camera"sv,     "shading"sv,   "reflection"sv,     "polygon_mode"sv,   "line_width"sv,
    "point_size"sv, "msaa"sv,      "global_ambient"sv, "lights"sv,         "materials"sv,
    "objects"sv,    "output"sv,    "backend"sv,        "blobs"sv,          "shaders"sv,
    "reference"sv,  "tolerance"sv, "heatmap"sv,        "reference_image"sv};
constexpr std::array kCameraFields{"projection"sv,   "eye"sv,  "target"sv, "up"sv,  "fov_y_deg"sv,
                                   "ortho_height"sv, "near"sv, "far"sv,    "gltf"sv};
constexpr std::array kLightFields{"name"sv,    "position"sv, "space"sv, "ambient"sv,
                                  "diffuse"sv, "specular"sv, "spot"sv,  "attenuation"sv};
constexpr std::array kSpotFields{"direction"sv, "cutoff_deg"sv, "exponent"sv};
constexpr std::array kMaterialFields{"ambient"sv, "diffuse"sv, "specular"sv, "shininess"sv,
                                     "emission"sv};
constexpr std::array kObjectFields{"name"sv,         "mesh"sv,    "material"sv, "transform"sv,
                                   "polygon_mode"sv, "shading"sv, "shaders"sv};
constexpr std::array kSphereFields{"primitive"sv, "radius"sv, "slices"sv, "stacks"sv, "exact"sv};
constexpr std::array kCubeFields{"primitive"sv, "size"sv};
constexpr std::array kPlaneFields{"primitive"sv, "size"sv, "subdivisions"sv};
constexpr std::array kTorusFields{"primitive"sv, "major_radius"sv, "minor_radius"sv, "slices"sv,
                                  "stacks"sv};
constexpr std::array kInlineFields{"positions"sv, "normals"sv, "indices"sv};
constexpr std::array kGltfMeshFields{"gltf"sv, "scene"sv, "lights"sv};
constexpr std::array kGltfSourceFields{"blob"sv, "file"sv};
constexpr std::array kTransformFields{"translate"sv, "rotate"sv, "scale"sv, "matrix"sv};
constexpr std::array kRotateFields{"axis"sv, "deg"sv};
constexpr std::array kOutputFields{"format"sv, "compression"sv, "filter"sv, "encoding"sv};

constexpr std::array<Choice<Op>, 3> kOps{
    {{"render", Op::render}, {"info", Op::info}, {"compare", Op::compare}}};
constexpr std::array<Choice<Projection>, 2> kProjections{
    {{"perspective", Projection::perspective}, {"orthographic", Projection::orthographic}}};
constexpr std::array<Choice<Shading>, 3> kShadings{
    {{"phong", Shading::phong}, {"gouraud", Shading::gouraud}, {"flat", Shading::flat}}};
constexpr std::array<Choice<Reflection>, 2> kReflections{
    {{"blinn-phong", Reflection::blinn_phong}, {"phong", Reflection::phong}}};
constexpr std::array<Choice<PolygonMode>, 3> kPolygonModes{
    {{"fill", PolygonMode::fill}, {"line", PolygonMode::line}, {"point", PolygonMode::point}}};
enum class Primitive { sphere, cube, plane, torus };
constexpr std::array<Choice<Primitive>, 4> kPrimitives{{{"sphere", Primitive::sphere},
                                                        {"cube", Primitive::cube},
                                                        {"plane", Primitive::plane},
                                                        {"torus", Primitive::torus}}};
constexpr std::array<Choice<int>, 1> kFormats{{{"png", 0}}};
constexpr std::array<Choice<PngFilter>, 4> kFilters{{{"none", PngFilter::none},
                                                     {"up", PngFilter::up},
                                                     {"paeth", PngFilter::paeth},
                                                     {"adaptive", PngFilter::adaptive}}};
constexpr std::array<Choice<OutputOptions::Encoding>, 2> kEncodings{
    {{"binary", OutputOptions::Encoding::binary}, {"base64", OutputOptions::Encoding::base64}}};
constexpr std::array<Choice<int>, 1> kBackends{{{"reference", 0}}};

// ---- sections ------------------------------------------------------------------------

/// A positive integer (pixels, samples...) below a server limit.
int limited(const Field& f, int limit, std::string_view flag) {
  const std::int64_t x = integer(f);
  if (x < 1) invalid(f.path + " must be at least 1, got " + f.dump(), f.path);
  if (x > limit) {
    fail(ErrorCode::limit_exceeded,
         f.path + " is " + f.dump() + ", over the limit of " + std::to_string(limit) +
             " (the server's " + std::string(flag) + ")",
         f.path);
  }
  return static_cast<int>(x);
}

int msaa_samples(const Field& f, int limit) {
  const std::int64_t x = integer(f);
  if (x != 1 && x != 2 && x != 4 && x != 8 && x != 16)
    invalid(f.path + " must be 1, 2, 4, 8 or 16, got " + f.dump(), f.path);
  if (x > limit) {
    fail(ErrorCode::limit_exceeded,
         f.path + " is " + f.dump() + ", over the limit of " + std::to_string(limit) +
             " (the server's --max-msaa)",
         f.path);
  }
  return static_cast<int>(x);
}

/// An array of at most `limit` elements.
void check_count(const Field& f, std::string_view what, int limit, std::string_view flag) {
  if (!f->is_array()) wrong_type(f, "an array");
  if (f->size() > static_cast<std::size_t>(limit)) {
    fail(ErrorCode::limit_exceeded,
         f.path + " has " + std::to_string(f->size()) + " " + std::string(what) +
             ", over the limit of " + std::to_string(limit) + " (the server's " +
             std::string(flag) + ")",
         f.path);
  }
}

/// A glTF asset an object's mesh names. Assets are loaded before the rest of the request,
/// since the materials, lights and cameras they bring can be overridden or chosen by name.
struct Import {
  std::size_t object = 0;     ///< index in "objects"
  std::string name;           ///< the object's name (default: its index): prefix of all it brings
  glm::dmat4 transform{1.0};  ///< the object's transform, applied to the whole asset
  std::shared_ptr<const GltfScene> scene;
};

struct Imports {
  std::vector<Import> list;
  std::map<std::string, Material> materials;            ///< "NAME/MATERIAL"
  std::vector<std::pair<std::string, Light>> lights;    ///< "NAME/NODE", placed in the world
  std::vector<std::pair<std::string, Camera>> cameras;  ///< "NAME/NODE", placed in the world

  const Import* find(std::size_t object) const {
    for (const Import& i : list)
      if (i.object == object) return &i;
    return nullptr;
  }

  /// The import whose "NAME/" prefixes `key`, or nullptr.
  const Import* owner(std::string_view key) const {
    for (const Import& i : list)
      if (key.size() > i.name.size() + 1 && key.starts_with(i.name) && key[i.name.size()] == '/')
        return &i;
    return nullptr;
  }
};

/// Names under "NAME/" of a glTF object belong to its asset: a request that names one the
/// asset does not have has a typo, not a new entry.
void check_imported_name(const std::string& key, const std::string& path, const Imports& imports,
                         std::string_view what, const std::vector<std::string_view>& known) {
  const Import* owner = imports.owner(key);
  if (owner == nullptr) return;
  std::vector<std::string_view> candidates;
  for (const std::string_view k : known)
    if (k.starts_with(owner->name + "/")) candidates.push_back(k);
  std::string message = in_quotes(key) + " at " + path + " names no " + std::string(what) +
                        " of the glTF asset of object " + in_quotes(owner->name);
  message += candidates.empty() ? "; the asset has none"
                                : "; its " + std::string(what) + "s: " + quoted_list(candidates);
  invalid(message + did_you_mean(key, candidates), path);
}

/// "camera": {"gltf": ...}: a camera of the request's glTF assets, by index or name.
Camera gltf_camera(const Field& f, const Imports& imports) {
  std::vector<std::string_view> names;
  for (const auto& c : imports.cameras) names.push_back(c.first);
  if (names.empty()) {
    invalid(f.path + " chooses a glTF camera, but " +
                (imports.list.empty() ? std::string("no object's mesh is a glTF asset")
                                      : std::string("the glTF assets' scenes have no cameras")),
            f.path);
  }
  if (f->is_string()) {
    const std::string name = text(f);
    for (const auto& c : imports.cameras)
      if (c.first == name) return c.second;
    invalid("no glTF camera " + in_quotes(name) + " at " + f.path +
                "; cameras: " + quoted_list(names) + did_you_mean(name, names),
            f.path);
  }
  const int index = integer_in(f, 0, std::numeric_limits<int>::max());
  if (static_cast<std::size_t>(index) >= names.size()) {
    invalid(f.path + " is " + f.dump() + ", but the glTF assets have " +
                std::to_string(names.size()) + " camera(s): " + quoted_list(names),
            f.path);
  }
  return imports.cameras[static_cast<std::size_t>(index)].second;
}

Camera parse_camera(const Field& f, const Imports& imports) {
  const Fields in(f, kCameraFields);
  Camera c;
  if (auto v = in["gltf"]) c = gltf_camera(v, imports);
  if (auto v = in["projection"]) c.projection = choice(v, "projection", kProjections);
  if (auto v = in["eye"]) c.eye = vec3(v);
  if (auto v = in["target"]) c.target = vec3(v);
  if (auto v = in["up"]) c.up = vec3(v);
  if (auto v = in["fov_y_deg"]) {
    c.fov_y_deg = number(v);
    if (!(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0))
      invalid(v.path + " must be in (0, 180), got " + v.dump(), v.path);
  }
  if (auto v = in["ortho_height"]) c.ortho_height = positive(v);
  if (auto v = in["near"]) c.near = positive(v);
  if (auto v = in["far"]) c.far = number(v);
  if (!(c.far > c.near)) {
    invalid(f.path + "/far must be greater than near (" + format_number(c.near) + "), got " +
                format_number(c.far),
            f.path + "/far");
  }
  const glm::dvec3 forward = c.target - c.eye;
  if (forward == glm::dvec3(0.0))
    invalid("camera eye and target are the same point", f.path + "/target");
  if (c.up == glm::dvec3(0.0)) invalid(f.path + "/up must not be the zero vector", f.path + "/up");
  const glm::dvec3 side = glm::cross(glm::normalize(forward), glm::normalize(c.up));
  if (!(glm::length(side) > 1e-9))
    invalid("camera up is parallel to the view direction (target - eye)", f.path + "/up");
  return c;
}

/// A material; fields absent from the request keep `m`'s values (the defaults, or an
/// imported glTF material's).
Material parse_material(const Field& f, Material m = {}) {
  const Fields in(f, kMaterialFields);
  if (auto v = in["ambient"]) m.ambient = colour3(v);
  if (auto v = in["diffuse"]) m.diffuse = colour34(v);
  if (auto v = in["specular"]) m.specular = colour3(v);
  if (auto v = in["shininess"]) m.shininess = non_negative(v);
  if (auto v = in["emission"]) m.emission = colour3(v);
  return m;
}

InlineMesh parse_inline_mesh(const Field& f) {
  const Fields in(f, kInlineFields);
  InlineMesh mesh;
  const Field positions = in["positions"];
  if (!positions) {
    invalid("an inline mesh at " + f.path + " needs \"positions\"",
            pointer_append(f.path, "positions"));
  }
  mesh.positions = number_array(positions);
  if (mesh.positions.empty() || mesh.positions.size() % 3 != 0) {
    invalid(positions.path +
                " must hold x, y, z per vertex (a non-zero multiple of 3 numbers), got " +
                std::to_string(mesh.positions.size()) + " numbers",
            positions.path);
  }
  const std::size_t vertices = mesh.positions.size() / 3;
  if (vertices > std::numeric_limits<std::uint32_t>::max())
    invalid(positions.path + " has more vertices than 32-bit indices reach", positions.path);
  if (auto v = in["normals"]) {
    mesh.normals = number_array(v);
    if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size()) {
      invalid(v.path + " must be empty or hold one x, y, z per vertex (" +
                  std::to_string(mesh.positions.size()) + " numbers), got " +
                  std::to_string(mesh.normals.size()),
              v.path);
    }
  }
  if (auto v = in["indices"]) {
    if (!v->is_array()) wrong_type(v, "an array of integers");
    if (v->empty() || v->size() % 3 != 0) {
      invalid(v.path + " must hold 3 indices per triangle (a non-zero multiple of 3), got " +
                  std::to_string(v->size()),
              v.path);
    }
    mesh.indices.reserve(v->size());
    for (const json& e : *v) {
      if (e.is_number_unsigned() && e.get<std::uint64_t>() < vertices) {
        mesh.indices.push_back(static_cast<std::uint32_t>(e.get<std::uint64_t>()));
        continue;
      }
      // The slow path, with messages: floats, negatives, out of range, wrong types.
      const Field element = v.element(mesh.indices.size());
      const std::int64_t index = integer(element);
      if (index < 0 || static_cast<std::uint64_t>(index) >= vertices) {
        invalid(element.path + " is " + element.dump() + ", but the mesh has " +
                    std::to_string(vertices) + " vertices",
                element.path);
      }
      mesh.indices.push_back(static_cast<std::uint32_t>(index));
    }
  } else if (vertices % 3 != 0) {
    invalid("without \"indices\", every 3 vertices of " + positions.path +
                " form a triangle, but it has " + std::to_string(vertices) + " vertices",
            positions.path);
  }
  return mesh;
}

MeshSource parse_mesh(const Field& f) {
  if (!f->is_object()) wrong_type(f, "an object");
  // glTF meshes are expanded by the caller (load_imports, parse); none reaches here.
  if (f->contains("gltf")) invalid("a glTF mesh is only allowed as an object's mesh", f.path);
  if (f->contains("positions") || f->contains("normals") || f->contains("indices"))
    return parse_inline_mesh(f);

  Primitive primitive = Primitive::sphere;
  if (const auto it = f->find("primitive"); it != f->end())
    primitive = choice(Field{&*it, f.path + "/primitive"}, "primitive", kPrimitives);
  switch (primitive) {
    case Primitive::sphere: {
      const Fields in(f, kSphereFields);
      SphereMesh m;
      if (auto v = in["radius"]) m.radius = positive(v);
      if (auto v = in["slices"]) m.slices = integer_in(v, 3, kMaxTessellation);
      if (auto v = in["stacks"]) m.stacks = integer_in(v, 2, kMaxTessellation);
      if (auto v = in["exact"]) m.exact = boolean(v);
      return m;
    }
    case Primitive::cube: {
      const Fields in(f, kCubeFields);
      CubeMesh m;
      if (auto v = in["size"]) m.size = positive(v);
      return m;
    }
    case Primitive::plane: {
      const Fields in(f, kPlaneFields);
      PlaneMesh m;
      if (auto v = in["size"]) m.size = positive(v);
      if (auto v = in["subdivisions"]) m.subdivisions = integer_in(v, 1, kMaxTessellation);
      return m;
    }
    case Primitive::torus: {
      const Fields in(f, kTorusFields);
      TorusMesh m;
      if (auto v = in["major_radius"]) m.major_radius = positive(v);
      if (auto v = in["minor_radius"]) m.minor_radius = positive(v);
      if (auto v = in["slices"]) m.slices = integer_in(v, 3, kMaxTessellation);
      if (auto v = in["stacks"]) m.stacks = integer_in(v, 3, kMaxTessellation);
      return m;
    }
  }
  return SphereMesh{};
}

bool all_finite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

glm::dmat4 parse_transform(const Field& f) {
  const Fields in(f, kTransformFields);
  glm::dmat4 model(1.0);
  if (auto matrix = in["matrix"]) {
    for (const std::string_view other : {"translate"sv, "rotate"sv, "scale"sv}) {
      if (in.has(other)) {
        invalid(f.path + " has both \"matrix\" and " + in_quotes(other) + "; give one or the other",
                matrix.path);
      }
    }
    const auto v = numbers(matrix, 16, 16);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) model[c][r] = v[static_cast<std::size_t>(c * 4 + r)];
    return model;
  }
  glm::dvec3 translate(0.0);
  glm::dvec3 axis(0.0, 1.0, 0.0);
  double deg = 0.0;
  glm::dvec3 scale(1.0);
  if (auto v = in["translate"]) translate = vec3(v);
  if (auto v = in["rotate"]) {
    const Fields rotate(v, kRotateFields);
    if (auto a = rotate["axis"]) axis = direction(a);
    if (auto d = rotate["deg"]) deg = number(d);
  }
  // A zero scale (or a singular matrix) is allowed: normals go through the cofactor matrix,
  // which stays defined for a flattened object (api/NUMERICS.md).
  if (auto v = in["scale"]) scale = vec3(v);
  model = compose_transform(translate, axis, deg, scale);
  if (!all_finite(model)) invalid(f.path + " does not give a finite matrix", f.path);
  return model;
}

/// Loads the glTF asset an object's mesh names ({"gltf": {"blob": N} | {"file": PATH}}).
std::shared_ptr<const GltfScene> load_asset(const Field& mesh, const RequestLimits& limits,
                                            Blobs blobs, const ParseContext& context) {
  const Fields in(mesh, kGltfMeshFields);
  GltfOptions options;
  options.asset_root = context.asset_root;
  options.limits.max_bytes = limits.max_asset_bytes;
  options.limits.max_triangles = limits.max_triangles;
  options.limits.max_objects = static_cast<std::size_t>(limits.max_objects);
  constexpr std::uint64_t kMaxU64 = std::numeric_limits<std::uint64_t>::max();
  options.limits.max_vertices = limits.max_triangles > kMaxU64 / 3
                                    ? kMaxU64
                                    : std::max<std::uint64_t>(3 * limits.max_triangles, 3);
  if (auto v = in["scene"]) {
    if (v->is_string()) {
      options.scene_name = text(v);
      if (options.scene_name.empty()) invalid(v.path + " must not be empty", v.path);
    } else {
      options.scene = integer_in(v, 0, std::numeric_limits<int>::max());
    }
  }
  if (auto v = in["lights"]) {
    if (!v->is_boolean()) wrong_type(v, "a boolean");
  }
  const Field source = in["gltf"];
  const Fields src(source, kGltfSourceFields);
  const Field blob = src["blob"];
  const Field file = src["file"];
  if (blob && file) invalid(source.path + " has both \"blob\" and \"file\"; give one", file.path);
  if (!blob && !file) {
    invalid(source.path + " needs \"blob\" (the index of a blob attached to the message) or " +
                "\"file\" (a path beneath the server's asset root)",
            source.path);
  }
  Result<std::shared_ptr<const GltfScene>> loaded =
      make_error(ErrorCode::internal, "the glTF asset was not loaded");
  const auto shared = [](Result<GltfScene> r) -> Result<std::shared_ptr<const GltfScene>> {
    if (!r) return r.error();
    return std::make_shared<const GltfScene>(std::move(r.value()));
  };
  const Field& at = blob ? blob : file;
  if (blob) {
    const int index = integer_in(blob, 0, std::numeric_limits<int>::max());
    if (static_cast<std::size_t>(index) >= blobs.size()) {
      invalid(blob.path + " is " + blob.dump() + ", but the message carries " +
                  std::to_string(blobs.size()) + " blob(s)",
              blob.path);
    }
    const auto bytes = blobs[static_cast<std::size_t>(index)];
    loaded = context.gltf_cache != nullptr ? context.gltf_cache->load(bytes, options)
                                           : shared(load_gltf(bytes, options));
  } else {
    const std::string path = text(file);
    if (context.asset_root.empty()) {
      fail(ErrorCode::asset_denied,
           file.path + " names the file " + in_quotes(path) +
               ", but file references are refused: the server has no asset root (start it with "
               "--asset-root DIR), or attach the asset as a blob",
           file.path);
    }
    loaded = context.gltf_cache != nullptr ? context.gltf_cache->load_file(path, options)
                                           : shared(load_gltf_file(path, options));
  }
  if (!loaded) {
    const Error& e = loaded.error();
    std::string message = "the glTF asset of " + at.path + ": " + e.message;
    if (e.code == ErrorCode::limit_exceeded) {
      message += " (the server's limits: --max-asset-bytes " +
                 std::to_string(limits.max_asset_bytes) + " per asset or file, --max-triangles " +
                 std::to_string(limits.max_triangles) + ", --max-objects " +
                 std::to_string(limits.max_objects) + ")";
    }
    fail(e.code, message, at.path);
  }
  return std::move(loaded.value());
}

/// Every object whose mesh is a glTF asset, loaded, with what it brings named and placed.
Imports load_imports(const Field& objects, const RequestLimits& limits, Blobs blobs,
                     const ParseContext& context) {
  Imports out;
  if (!objects) return out;
  check_count(objects, "objects", limits.max_objects, "--max-objects");
  for (std::size_t i = 0; i < objects->size(); ++i) {
    const Field element = objects.element(i);
    if (!element->is_object()) continue;
    const auto mesh = element->find("mesh");
    if (mesh == element->end() || !mesh->is_object() || !mesh->contains("gltf")) continue;
    const Fields in(element, kObjectFields);
    Import import;
    import.object = i;
    import.name = std::to_string(i);
    if (auto v = in["name"]) {
      import.name = text(v);
      if (import.name.empty()) invalid(v.path + " must not be empty", v.path);
    }
    if (auto v = in["transform"]) import.transform = parse_transform(v);
    const Field mesh_field = in["mesh"];
    import.scene = load_asset(mesh_field, limits, blobs, context);
    const GltfScene& scene = *import.scene;
    const std::string prefix = import.name + "/";
    for (const auto& [name, material] : scene.materials)
      out.materials.emplace(prefix + name, material);
    for (const GltfCamera& c : scene.cameras)
      out.cameras.emplace_back(prefix + c.name, place_camera(c.camera_data, import.transform));
    const auto lights = mesh->find("lights");
    if (lights == mesh->end() || lights->get<bool>()) {
      for (const GltfLight& l : scene.lights)
        out.lights.emplace_back(prefix + l.name, place_light(l.light_data, import.transform));
    }
    out.list.push_back(std::move(import));
  }
  return out;
}

/// The scene objects of a glTF object: one per primitive instance, "NAME/NODE/PRIMITIVE".
/// The object's material (when given) replaces the asset's on every primitive; its
/// transform places the whole asset.
std::vector<Object> expand_import(const Field& f, const Import& import, const Scene& scene) {
  const Fields in(f, kObjectFields);
  std::optional<std::string> material;
  if (auto v = in["material"]) {
    material = text(v);
    if (*material != "default" && !scene.materials.contains(*material)) {
      std::vector<std::string_view> known{"default"};
      for (const auto& entry : scene.materials)
        if (entry.first != "default") known.push_back(entry.first);
      invalid("unknown material " + in_quotes(*material) + " at " + v.path +
                  "; known materials: " + quoted_list(known) + did_you_mean(*material, known),
              v.path);
    }
  }
  std::optional<PolygonMode> polygon_mode;
  std::optional<Shading> shading;
  if (auto v = in["polygon_mode"]) polygon_mode = choice(v, "polygon_mode", kPolygonModes);
  if (auto v = in["shading"]) shading = choice(v, "shading", kShadings);
  std::vector<Object> out;
  out.reserve(import.scene->objects.size());
  for (const GltfObject& g : import.scene->objects) {
    Object o;
    o.name = import.name + "/" + g.name;
    o.mesh = g.mesh_data;
    if (material) {
      o.material = *material;
    } else {
      o.material = g.material.empty() ? "default" : import.name + "/" + g.material;
    }
    o.model = import.transform * g.model;
    o.polygon_mode = polygon_mode;
    o.shading = shading;
    out.push_back(std::move(o));
  }
  return out;
}

Object parse_object(const Field& f, const Scene& scene) {
  const Fields in(f, kObjectFields);
  Object o;
  if (auto v = in["name"]) {
    o.name = text(v);
    if (o.name.empty()) invalid(v.path + " must not be empty", v.path);
  }
  if (auto v = in["mesh"]) o.mesh = parse_mesh(v);
  if (auto v = in["material"]) {
    o.material = text(v);
    if (o.material != "default" && !scene.materials.contains(o.material)) {
      std::vector<std::string_view> known{"default"};
      for (const auto& entry : scene.materials)
        if (entry.first != "default") known.push_back(entry.first);
      invalid("unknown material " + in_quotes(o.material) + " at " + v.path +
                  "; known materials: " + quoted_list(known) + did_you_mean(o.material, known),
              v.path);
    }
  }
  if (auto v = in["transform"]) o.model = parse_transform(v);
  if (auto v = in["polygon_mode"]) o.polygon_mode = choice(v, "polygon_mode", kPolygonModes);
  if (auto v = in["shading"]) o.shading = choice(v, "shading", kShadings);
  return o;
}

void parse_space(const Field& f, const Scene& scene, Light& light) {
  const std::string s = text(f);
  if (s == "world") {
    light.space = LightSpace::world;
    return;
  }
  if (s == "view") {
    light.space = LightSpace::view;
    return;
  }
  constexpr std::string_view kPrefix = "object:";
  const std::string name = s.starts_with(kPrefix) ? s.substr(kPrefix.size()) : std::string();
  // Every space this request could name, for the hint: "objct:ball" is 1 from "object:ball".
  std::vector<std::string> spaces{"world", "view"};
  std::vector<std::string_view> names;
  for (const Object& o : scene.objects) {
    if (o.name.empty()) continue;
    if (o.name == name) {
      light.space = LightSpace::object;
      light.space_object = name;
      return;
    }
    names.push_back(o.name);
    spaces.push_back(std::string(kPrefix) + o.name);
  }
  const std::vector<std::string_view> candidates(spaces.begin(), spaces.end());
  const std::string hint = did_you_mean(s, candidates);
  if (!s.starts_with(kPrefix)) {
    constexpr std::array<std::string_view, 3> kSpaces{"world", "view", "object:NAME"};
    invalid("unknown light space " + in_quotes(s) + " at " + f.path + " (expected " +
                quoted_list(kSpaces) + ")" + hint,
            f.path);
  }
  std::string message = "light space " + in_quotes(s) + " at " + f.path + " names no object";
  message += names.empty() ? std::string("; no object has a name")
                           : "; named objects: " + quoted_list(names);
  invalid(message + hint, f.path);
}

/// A light; fields absent from the request keep `l`'s values (the defaults, or an imported
/// glTF light's).
Light parse_light(const Field& f, const Scene& scene, Light l = {}) {
  const Fields in(f, kLightFields);
  if (auto v = in["name"]) {
    if (text(v).empty()) invalid(v.path + " must not be empty", v.path);
  }
  if (auto v = in["position"]) {
    const auto p = numbers(v, 4, 4);
    if (p[3] == 0.0) {
      if (p[0] == 0.0 && p[1] == 0.0 && p[2] == 0.0) {
        invalid(v.path + " is a parallel light (w = 0) with no direction (x, y, z all 0)", v.path);
      }
      l.position = glm::dvec4(p[0], p[1], p[2], 0.0);
    } else {
      // Homogeneous: any w != 0 is the point (x, y, z) / w.
      const glm::dvec3 point = glm::dvec3(p[0], p[1], p[2]) / p[3];
      if (!std::isfinite(point.x) || !std::isfinite(point.y) || !std::isfinite(point.z))
        invalid(v.path + ": (x, y, z) / w is not finite", v.path);
      l.position = glm::dvec4(point, 1.0);
    }
  }
  if (auto v = in["space"]) parse_space(v, scene, l);
  if (auto v = in["ambient"]) l.ambient = colour3(v);
  if (auto v = in["diffuse"]) l.diffuse = colour3(v);
  if (auto v = in["specular"]) l.specular = colour3(v);
  if (auto v = in["attenuation"]) {
    l.attenuation = colour3(v);
    if (l.attenuation == glm::dvec3(0.0)) {
      invalid(v.path + " must not be all zero (1 / (c0 + c1 d + c2 d^2) would be infinite)",
              v.path);
    }
  }
  if (auto v = in["spot"]) {
    if (l.position.w == 0.0) {
      invalid(v.path + ": a spotlight needs a point light, but " + f.path +
                  "/position has w = 0 (a parallel light)",
              v.path);
    }
    const Fields spot_in(v, kSpotFields);
    Spot spot = l.spot.value_or(Spot{});
    if (auto d = spot_in["direction"]) spot.direction = direction(d);
    if (auto c = spot_in["cutoff_deg"]) {
      spot.cutoff_deg = number(c);
      if (!(spot.cutoff_deg >= 0.0 && spot.cutoff_deg <= 90.0))
        invalid(c.path + " must be in [0, 90], got " + c.dump(), c.path);
    }
    if (auto e = spot_in["exponent"]) spot.exponent = non_negative(e);
    l.spot = spot;
  }
  if (l.spot && l.position.w == 0.0) {
    invalid(f.path + "/position has w = 0 (a parallel light), but the light is a spotlight",
            f.path + "/position");
  }
  return l;
}

/// A light's "name", or "" when it has none (parse_light checks it).
std::string light_name(const Field& f) {
  if (!f->is_object()) return {};
  const auto it = f->find("name");
  return it != f->end() && it->is_string() ? it->get<std::string>() : std::string();
}

OutputOptions parse_output(const Field& f) {
  const Fields in(f, kOutputFields);
  OutputOptions out;
  if (auto v = in["format"]) {
    (void)choice(v, "format", kFormats);
    out.format = "png";
  }
  if (auto v = in["compression"]) out.compression = integer_in(v, 0, 12);
  if (auto v = in["filter"]) out.filter = choice(v, "filter", kFilters);
  if (auto v = in["encoding"]) out.encoding = choice(v, "encoding", kEncodings);
  return out;
}

Request parse(const json& j, const RequestLimits& limits, Blobs blobs,
              const ParseContext& context) {
  const Fields in(Field{&j, ""}, kRequestFields);
  Request r;
  Scene& s = r.scene;

  if (auto v = in["id"]) {
    if (!v->is_string() && !v->is_number() && !v->is_null())
      wrong_type(v, "a string, a number or null");
    r.id = *v;
  }
  if (auto v = in["op"]) r.op = choice(v, "op", kOps);
  if (auto v = in["width"]) s.width = limited(v, limits.max_width, "--max-width");
  if (auto v = in["height"]) s.height = limited(v, limits.max_height, "--max-height");
  if (auto v = in["background"]) s.background = colour34(v);
  const Imports imports = load_imports(in["objects"], limits, blobs, context);
  if (auto v = in["camera"]) s.camera = parse_camera(v, imports);
  if (auto v = in["shading"]) s.shading = choice(v, "shading", kShadings);
  if (auto v = in["reflection"]) s.reflection = choice(v, "reflection", kReflections);
  if (auto v = in["polygon_mode"]) s.polygon_mode = choice(v, "polygon_mode", kPolygonModes);
  if (auto v = in["line_width"]) s.line_width = positive(v);
  if (auto v = in["point_size"]) s.point_size = positive(v);
  if (auto v = in["msaa"]) s.msaa = msaa_samples(v, limits.max_msaa);
  if (auto v = in["global_ambient"]) s.global_ambient = colour3(v);

  if (auto v = in["materials"]) {
    if (!v->is_object()) wrong_type(v, "an object mapping names to materials");
    std::vector<std::string_view> imported;
    for (const auto& entry : imports.materials) imported.push_back(entry.first);
    for (const auto& [name, value] : v->items()) {
      const Field m{&value, pointer_append(v.path, name)};
      if (name.empty()) invalid("material names must not be empty", m.path);
      const auto base = imports.materials.find(name);
      if (base == imports.materials.end())
        check_imported_name(name, m.path, imports, "material", imported);
      s.materials.emplace(
          name, parse_material(m, base == imports.materials.end() ? Material{} : base->second));
    }
  }
  // An asset's materials, unless the request overrode them above.
  for (const auto& [name, material] : imports.materials) s.materials.emplace(name, material);

  if (auto v = in["objects"]) {
    check_count(v, "objects", limits.max_objects, "--max-objects");
    std::map<std::string, std::size_t, std::less<>> first_use;
    const auto claim = [&](const std::string& name, std::size_t i, const Field& element) {
      const auto [it, fresh] = first_use.emplace(name, i);
      if (!fresh) {
        const std::string path = element.path + "/name";
        invalid("object name " + in_quotes(name) + " at " + path + " is already used by " +
                    pointer_append(v.path, it->second),
                path);
      }
    };
    for (std::size_t i = 0; i < v->size(); ++i) {
      const Field element = v.element(i);
      if (const Import* import = imports.find(i)) {
        claim(import->name, i, element);
        for (Object& o : expand_import(element, *import, s)) {
          claim(o.name, i, element);
          s.objects.push_back(std::move(o));
          r.object_sources.push_back(i);
        }
        continue;
      }
      Object o = parse_object(element, s);
      if (!o.name.empty()) claim(o.name, i, element);
      s.objects.push_back(std::move(o));
      r.object_sources.push_back(i);
    }
    if (s.objects.size() > static_cast<std::size_t>(limits.max_objects)) {
      fail(ErrorCode::limit_exceeded,
           "the glTF assets expand the scene to " + std::to_string(s.objects.size()) +
               " objects, over the limit of " + std::to_string(limits.max_objects) +
               " (the server's --max-objects)",
           "/objects");
    }
  } else {
    Object ball;
    ball.name = "ball";
    s.objects.push_back(std::move(ball));
    r.object_sources.push_back(0);
  }

  // The request's lights, then the assets' (a request light named like an asset's light
  // overrides that one in place). Without "lights", the default light only when no asset
  // brings any.
  std::vector<std::pair<std::string, Light>> imported_lights = imports.lights;
  if (auto v = in["lights"]) {
    check_count(v, "lights", limits.max_lights, "--max-lights");
    std::vector<std::string_view> imported;
    for (const auto& entry : imports.lights) imported.push_back(entry.first);
    for (std::size_t i = 0; i < v->size(); ++i) {
      const Field element = v.element(i);
      const std::string name = light_name(element);
      const auto base = std::find_if(imported_lights.begin(), imported_lights.end(),
                                     [&](const auto& entry) { return entry.first == name; });
      if (!name.empty() && base != imported_lights.end()) {
        base->second = parse_light(element, s, base->second);
        continue;
      }
      if (!name.empty())
        check_imported_name(name, element.path + "/name", imports, "light", imported);
      s.lights.push_back(parse_light(element, s));
    }
  } else if (imported_lights.empty()) {
    s.lights.push_back(Light{});
  }
  for (auto& entry : imported_lights) s.lights.push_back(std::move(entry.second));
  if (s.lights.size() > static_cast<std::size_t>(limits.max_lights)) {
    fail(ErrorCode::limit_exceeded,
         "the scene has " + std::to_string(s.lights.size()) +
             " lights with those of its glTF assets, over the limit of " +
             std::to_string(limits.max_lights) + " (the server's --max-lights)",
         "/lights");
  }

  std::uint64_t triangles = 0;
  for (const Object& o : s.objects) triangles += triangle_count(o.mesh);
  if (triangles > limits.max_triangles) {
    fail(ErrorCode::limit_exceeded,
         "the scene has " + std::to_string(triangles) + " triangles, over the limit of " +
             std::to_string(limits.max_triangles) + " (the server's --max-triangles)",
         "/objects");
  }

  if (auto v = in["output"]) r.output = parse_output(v);
  if (auto v = in["backend"]) {
    (void)choice(v, "backend", kBackends);
    r.backend = "reference";
  }
  if (auto v = in["blobs"]) {
    if (!v->is_array()) wrong_type(v, "an array of byte counts");
    for (std::size_t i = 0; i < v->size(); ++i) {
      const Field element = v.element(i);
      if (integer(element) < 0)
        invalid(element.path + " must be non-negative, got " + element.dump(), element.path);
    }
  }
  // Custom shaders and the compare op's fields (request_shaders.cpp).
  if (auto custom = parse_custom_fields(j, limits, blobs, context, r); !custom)
    throw RequestFailure{custom.error()};
  return r;
}

}  // namespace

Result<Request> parse_request(const nlohmann::json& j, const RequestLimits& limits, Blobs blobs,
                              const ParseContext& context) {
  try {
    return parse(j, limits, blobs, context);
  } catch (RequestFailure& failure) {
    return std::move(failure.error);
  }
}

}  // namespace shadepipe::server
