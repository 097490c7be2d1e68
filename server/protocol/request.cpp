// The top level of a request (request.hpp): the request's own fields, its sections in the
// order they depend on each other, and the limits over the whole scene.
//
// Order matters in five places: glTF assets are loaded first (they bring materials, lights
// and cameras that the request may override or choose by name: gltf_import.cpp), textures
// before materials and materials before objects (each names the one before), objects
// before lights (a light may move with a named object), and the triangle limit comes once
// every mesh is known. Custom
// shaders and the compare op's fields come last (custom_shader_fields.cpp,
// compare_fields.cpp); the compare op's reference is a second request, parsed here.
//
// The readers (shadepipe/json/reader.hpp) throw json_reader::JsonFailure; parse_request is
// where it is caught.
#include "protocol/request.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include <shadepipe/json/reader.hpp>
#include <shadepipe/mesh.hpp>

#include "protocol/request/accuracy_fields.hpp"
#include "protocol/request/compare_fields.hpp"
#include "protocol/request/custom_shader_fields.hpp"
#include "protocol/request/gltf_import.hpp"
#include "protocol/request/scene_sections.hpp"
#include "protocol/request/texture_fields.hpp"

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

using namespace request_detail;

using json_reader::choice;
using json_reader::fail;
using json_reader::Field;
using json_reader::Fields;
using json_reader::in_quotes;
using json_reader::integer;
using json_reader::invalid;
using json_reader::non_negative;
using json_reader::positive;
using json_reader::wrong_type;
using nlohmann::json;

constexpr std::array kRequestFields{
    "id"sv,         "op"sv,        "width"sv,          "height"sv,          "background"sv,
    "camera"sv,     "shading"sv,   "reflection"sv,     "polygon_mode"sv,    "line_width"sv,
    "point_size"sv, "msaa"sv,      "global_ambient"sv, "lights"sv,          "materials"sv,
    "objects"sv,    "output"sv,    "backend"sv,        "blobs"sv,           "shaders"sv,
    "reference"sv,  "tolerance"sv, "heatmap"sv,        "reference_image"sv, "textures"sv,
    "exposure"sv,   "accuracy"sv};
constexpr std::array<Choice<Op>, 4> kOps{
    {{"render", Op::render}, {"info", Op::info}, {"compare", Op::compare}, {"ping", Op::ping}}};
constexpr std::array<Choice<Reflection>, 2> kReflections{
    {{"blinn-phong", Reflection::blinn_phong}, {"phong", Reflection::phong}}};
constexpr std::array<Choice<int>, 1> kBackends{{{"reference", 0}}};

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
  // Textures before materials, which name them.
  if (auto v = in["textures"]) s.textures = parse_textures(v, limits, blobs, context);
  r.warnings.insert(r.warnings.end(), imports.warnings.begin(), imports.warnings.end());
  if (auto v = in["camera"]) {
    // A glTF camera (after the camera's own field check) is the base the rest overrides.
    Camera base;
    if (auto g = Fields(v, kCameraFields)["gltf"]) base = gltf_camera(g, imports);
    s.camera = parse_camera(v, base);
  }
  if (auto v = in["shading"]) s.shading = choice(v, "shading", kShadings);
  if (auto v = in["reflection"]) s.reflection = choice(v, "reflection", kReflections);
  if (auto v = in["polygon_mode"]) s.polygon_mode = choice(v, "polygon_mode", kPolygonModes);
  if (auto v = in["line_width"]) s.line_width = positive(v);
  if (auto v = in["point_size"]) s.point_size = positive(v);
  if (auto v = in["msaa"]) s.msaa = msaa_samples(v, limits.max_msaa);
  if (auto v = in["global_ambient"]) s.global_ambient = colour3(v);
  if (auto v = in["exposure"]) s.exposure = non_negative(v);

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
      const Material& read =
          s.materials
              .emplace(name,
                       parse_material(m, s.textures,
                                      base == imports.materials.end() ? Material{} : base->second))
              .first->second;
      if (value.contains("texture_transform") && read.diffuse_texture.empty()) {
        r.warnings.push_back(pointer_append(m.path, "texture_transform") +
                             ": the material has no texture, so its transform does nothing");
      }
    }
  }
  // An asset's materials, unless the request overrode them above.
  for (const auto& [name, material] : imports.materials) s.materials.emplace(name, material);
  for (const auto& [name, texture] : imports.textures) s.textures.emplace(name, texture);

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

  std::uint64_t primitives = 0;
  bool only_triangles = true;
  for (const Object& o : s.objects) {
    primitives += triangle_count(o.mesh);  // a line or a point counts as one
    const auto* m = std::get_if<InlineMesh>(&o.mesh);
    if (m != nullptr && m->topology != Topology::triangles) only_triangles = false;
  }
  // info and ping draw nothing: the default scene they carry is not held to the limit (with
  // --max-triangles below its 3968 triangles, info would otherwise fail).
  const bool draws = r.op == Op::render || r.op == Op::compare;
  if (draws && primitives > limits.max_triangles) {
    fail(ErrorCode::limit_exceeded,
         "the scene has " + std::to_string(primitives) +
             (only_triangles ? " triangles" : " primitives (triangles, lines and points)") +
             ", over the limit of " + std::to_string(limits.max_triangles) +
             " (the server's --max-triangles)",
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
  read_custom_shaders(j, limits.max_shader_bytes, r.object_sources, s);
  r.accuracy = read_accuracy(j, r.object_sources, limits.max_msaa);
  if (auto spec = read_compare_fields(j, r.op == Op::compare, limits, blobs, context)) {
    if (spec->reference_file) {  // a stored image: no configuration to render
      r.compare = std::move(spec);
      return r;
    }
    auto reference = parse_request(reference_request(j), limits, blobs, context);
    if (!reference) {
      Error e = reference.error();
      e.message =
          "the reference configuration (the request with \"reference\" applied): " + e.message;
      e.path = "/reference" + e.path;
      throw json_reader::JsonFailure{std::move(e)};
    }
    spec->reference = std::move(reference->scene);
    spec->reference_backend = reference->backend;
    r.compare = std::move(spec);
  }
  return r;
}

}  // namespace

Result<Request> parse_request(const nlohmann::json& j, const RequestLimits& limits, Blobs blobs,
                              const ParseContext& context) {
  return json_reader::catch_failure([&] { return parse(j, limits, blobs, context); });
}

}  // namespace shadepipe::server