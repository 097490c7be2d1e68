// The scene sections of a request (scene_sections.hpp), field by field.
//
// The readers get the JSON pointer of the value they read (json_reader::Field), so each
// refusal names the exact field; pointers of array elements are only built on failure,
// which keeps large inline meshes cheap.
#include "protocol/request/scene_sections.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <variant>
#include <vector>

#include <shadepipe/mesh.hpp>

#include "protocol/request/texture_fields.hpp"

namespace shadepipe::server::request_detail {

using json_reader::boolean;
using json_reader::choice;
using json_reader::did_you_mean;
using json_reader::fail;
using json_reader::Fields;
using json_reader::format_number;
using json_reader::in_quotes;
using json_reader::integer;
using json_reader::integer_in;
using json_reader::invalid;
using json_reader::non_negative;
using json_reader::number;
using json_reader::number_array;
using json_reader::numbers;
using json_reader::positive;
using json_reader::quoted_list;
using json_reader::text;
using json_reader::wrong_type;
using nlohmann::json;

namespace {

constexpr std::array kLightFields{"name"sv,    "position"sv, "space"sv, "ambient"sv,
                                  "diffuse"sv, "specular"sv, "spot"sv,  "attenuation"sv};
constexpr std::array kSpotFields{"direction"sv, "cutoff_deg"sv, "exponent"sv};
constexpr std::array kMaterialFields{"ambient"sv,  "diffuse"sv, "specular"sv,         "shininess"sv,
                                     "emission"sv, "texture"sv, "texture_transform"sv};
constexpr std::array kSphereFields{"primitive"sv, "radius"sv, "slices"sv, "stacks"sv, "exact"sv};
constexpr std::array kCubeFields{"primitive"sv, "size"sv};
constexpr std::array kPlaneFields{"primitive"sv, "size"sv, "subdivisions"sv};
constexpr std::array kTorusFields{"primitive"sv, "major_radius"sv, "minor_radius"sv, "slices"sv,
                                  "stacks"sv};
constexpr std::array kInlineFields{"positions"sv, "normals"sv, "indices"sv,
                                   "topology"sv,  "colors"sv,  "texcoords"sv};
constexpr std::array kTransformFields{"translate"sv, "rotate"sv, "scale"sv, "matrix"sv};
constexpr std::array kRotateFields{"axis"sv, "deg"sv};
constexpr std::array kOutputFields{"format"sv,   "compression"sv, "filter"sv,
                                   "encoding"sv, "precision"sv,   "depth"sv};
constexpr std::array<Choice<Projection>, 2> kProjections{
    {{"perspective", Projection::perspective}, {"orthographic", Projection::orthographic}}};
constexpr std::array<Choice<Topology>, 5> kTopologies{{{"triangles", Topology::triangles},
                                                       {"points", Topology::points},
                                                       {"lines", Topology::lines},
                                                       {"line_loop", Topology::line_loop},
                                                       {"line_strip", Topology::line_strip}}};
enum class Primitive { sphere, cube, plane, torus };
constexpr std::array<Choice<Primitive>, 4> kPrimitives{{{"sphere", Primitive::sphere},
                                                        {"cube", Primitive::cube},
                                                        {"plane", Primitive::plane},
                                                        {"torus", Primitive::torus}}};
constexpr std::array<Choice<ImageFormat>, 3> kFormats{
    {{"png", ImageFormat::png}, {"exr", ImageFormat::exr}, {"tiff", ImageFormat::tiff}}};
constexpr std::array<Choice<bool>, 2> kPrecisions{{{"half", false}, {"float", true}}};
/// The compression levels named rather than numbered (the numbers are libdeflate's).
constexpr std::array<Choice<int>, 1> kCompressions{{{"fast", kPngFast}}};
constexpr std::array<Choice<PngFilter>, 4> kFilters{{{"none", PngFilter::none},
                                                     {"up", PngFilter::up},
                                                     {"paeth", PngFilter::paeth},
                                                     {"adaptive", PngFilter::adaptive}}};
constexpr std::array<Choice<OutputOptions::Encoding>, 2> kEncodings{
    {{"binary", OutputOptions::Encoding::binary}, {"base64", OutputOptions::Encoding::base64}}};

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

}  // namespace

glm::dvec3 vec3(const Field& f) {
  const auto v = numbers(f, 3, 3);
  return {v[0], v[1], v[2]};
}

glm::dvec3 colour3(const Field& f) {
  const auto v = numbers(f, 3, 3);
  check_non_negative(f, v);
  return {v[0], v[1], v[2]};
}

glm::dvec4 colour34(const Field& f) {
  const auto v = numbers(f, 3, 4);
  check_non_negative(f, v);
  if (v.size() == 4 && v[3] > 1.0) {
    const std::string path = pointer_append(f.path, 3);
    invalid(path + " (alpha) must be in [0, 1], got " + format_number(v[3]), path);
  }
  return {v[0], v[1], v[2], v.size() == 4 ? v[3] : 1.0};
}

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

Camera parse_camera(const Field& f, Camera c) {
  const Fields in(f, kCameraFields);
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
  if (auto v = in["fit"]) c.fit = boolean(v);
  if (c.fit) {
    // What fit computes, the request cannot also give: one of the two would be ignored.
    for (const std::string_view fitted : {"near"sv, "far"sv, "ortho_height"sv}) {
      if (!in.has(fitted)) continue;
      if (fitted == "ortho_height" && c.projection != Projection::orthographic) continue;
      const std::string path = pointer_append(f.path, fitted);
      invalid(path + ": with \"fit\", " +
                  (fitted == "ortho_height" ? std::string("ortho_height is")
                                            : std::string("near and far are")) +
                  " computed from the bounds of the scene; leave " + std::string(fitted) + " out",
              path);
    }
  }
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

Material parse_material(const Field& f, const std::map<std::string, Texture>& textures,
                        Material m) {
  const Fields in(f, kMaterialFields);
  if (auto v = in["ambient"]) m.ambient = colour3(v);
  if (auto v = in["diffuse"]) m.diffuse = colour34(v);
  if (auto v = in["specular"]) m.specular = colour3(v);
  if (auto v = in["shininess"]) m.shininess = non_negative(v);
  if (auto v = in["emission"]) m.emission = colour3(v);
  if (auto v = in["texture"]) m.diffuse_texture = texture_name(v, textures);
  if (auto v = in["texture_transform"]) m.diffuse_texture_transform = parse_texture_transform(v);
  return m;
}

namespace {

/// How the vertices (or indices) of a topology group into primitives: `per` each (3 per
/// triangle, 2 per line, 1 per point; 1 for strips and loops, which share them), and at
/// least `least` in all.
struct Grouping {
  std::size_t per;
  std::size_t least;
  std::string_view primitive;
};

Grouping grouping(Topology t) {
  switch (t) {
    case Topology::triangles:
      return {3, 3, "triangle"};
    case Topology::lines:
      return {2, 2, "line"};
    case Topology::points:
      return {1, 1, "point"};
    case Topology::line_loop:
    case Topology::line_strip:
      break;
  }
  return {1, 2, "line"};
}

std::string_view topology_name(Topology t) {
  for (const auto& c : kTopologies)
    if (c.value == t) return c.name;
  return "triangles";
}

/// "colors": empty, or 3 (RGB, alpha 1) or 4 (RGBA) numbers per vertex in [0, 1], as RGBA.
std::vector<double> vertex_colours(const Field& f, std::size_t vertices) {
  const std::vector<double> c = number_array(f);
  if (c.empty()) return {};
  if (c.size() != 3 * vertices && c.size() != 4 * vertices) {
    invalid(f.path + " must be empty or hold 3 (RGB) or 4 (RGBA) numbers per vertex (" +
                std::to_string(3 * vertices) + " or " + std::to_string(4 * vertices) +
                " numbers for " + std::to_string(vertices) + " vertices), got " +
                std::to_string(c.size()),
            f.path);
  }
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!(c[k] >= 0.0 && c[k] <= 1.0)) {
      const std::string path = pointer_append(f.path, k);
      invalid(path + " must be in [0, 1], got " + format_number(c[k]), path);
    }
  }
  if (c.size() == 4 * vertices) return c;
  std::vector<double> rgba;
  rgba.reserve(4 * vertices);
  for (std::size_t v = 0; v < vertices; ++v) {
    rgba.insert(rgba.end(), c.begin() + static_cast<std::ptrdiff_t>(3 * v),
                c.begin() + static_cast<std::ptrdiff_t>(3 * v + 3));
    rgba.push_back(1.0);
  }
  return rgba;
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
  if (auto v = in["topology"]) mesh.topology = choice(v, "topology", kTopologies);
  const Grouping group = grouping(mesh.topology);
  const std::string topology(topology_name(mesh.topology));
  if (auto v = in["normals"]) {
    mesh.normals = number_array(v);
    if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size()) {
      invalid(v.path + " must be empty or hold one x, y, z per vertex (" +
                  std::to_string(mesh.positions.size()) + " numbers), got " +
                  std::to_string(mesh.normals.size()),
              v.path);
    }
  }
  if (auto v = in["colors"]) mesh.colors = vertex_colours(v, vertices);
  if (auto v = in["texcoords"]) {
    mesh.texcoords = number_array(v);
    if (!mesh.texcoords.empty() && mesh.texcoords.size() != 2 * vertices) {
      invalid(v.path + " must be empty or hold one u, v per vertex (" +
                  std::to_string(2 * vertices) + " numbers), got " +
                  std::to_string(mesh.texcoords.size()),
              v.path);
    }
  }
  if (auto v = in["indices"]) {
    if (!v->is_array()) wrong_type(v, "an array of integers");
    if (group.per > 1 && (v->empty() || v->size() % group.per != 0)) {
      invalid(v.path + " must hold " + std::to_string(group.per) + " indices per " +
                  std::string(group.primitive) + " (a non-zero multiple of " +
                  std::to_string(group.per) + "), got " + std::to_string(v->size()),
              v.path);
    }
    if (v->size() < group.least) {
      invalid(v.path + " must hold at least " + std::to_string(group.least) + " " +
                  (group.least == 1 ? "index" : "indices") + " for \"" + topology + "\", got " +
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
  } else if (vertices % group.per != 0) {
    invalid("without \"indices\", every " + std::to_string(group.per) + " vertices of " +
                positions.path + " form a " + std::string(group.primitive) + ", but it has " +
                std::to_string(vertices) + " vertices",
            positions.path);
  } else if (vertices < group.least) {
    invalid("a \"" + topology + "\" mesh needs at least " + std::to_string(group.least) +
                " vertices, but " + positions.path + " has " + std::to_string(vertices),
            positions.path);
  }
  return mesh;
}

MeshSource parse_mesh(const Field& f) {
  if (!f->is_object()) wrong_type(f, "an object");
  // glTF meshes are expanded by the caller (load_imports, parse); none reaches here.
  if (f->contains("gltf")) invalid("a glTF mesh is only allowed as an object's mesh", f.path);
  for (const std::string_view field : kInlineFields)
    if (f->contains(field)) return parse_inline_mesh(f);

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

}  // namespace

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

std::string material_name(const Field& f, const Scene& scene) {
  std::string name = text(f);
  if (name != "default" && !scene.materials.contains(name)) {
    std::vector<std::string_view> known{"default"};
    for (const auto& entry : scene.materials)
      if (entry.first != "default") known.push_back(entry.first);
    invalid("unknown material " + in_quotes(name) + " at " + f.path +
                "; known materials: " + quoted_list(known) + did_you_mean(name, known),
            f.path);
  }
  return name;
}

Object parse_object(const Field& f, const Scene& scene) {
  const Fields in(f, kObjectFields);
  Object o;
  if (auto v = in["name"]) {
    o.name = text(v);
    if (o.name.empty()) invalid(v.path + " must not be empty", v.path);
  }
  if (auto v = in["mesh"]) o.mesh = parse_mesh(v);
  if (auto v = in["material"]) o.material = material_name(v, scene);
  if (auto v = in["transform"]) o.model = parse_transform(v);
  if (auto v = in["polygon_mode"]) o.polygon_mode = choice(v, "polygon_mode", kPolygonModes);
  if (auto v = in["shading"]) o.shading = choice(v, "shading", kShadings);
  return o;
}

namespace {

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

}  // namespace

Light parse_light(const Field& f, const Scene& scene, Light l) {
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

std::string light_name(const Field& f) {
  if (!f->is_object()) return {};
  const auto it = f->find("name");
  return it != f->end() && it->is_string() ? it->get<std::string>() : std::string();
}

OutputOptions parse_output(const Field& f) {
  const Fields in(f, kOutputFields);
  OutputOptions out;
  if (auto v = in["format"]) {
    out.format = choice(v, "format", kFormats);
    if (out.format != ImageFormat::png && !image_codec_built())
      fail(ErrorCode::unsupported_format,
           "\"" + std::string(to_string(out.format)) +
               "\" output needs OpenImageIO, which this build of shadepipe leaves out; ask for "
               "\"png\"",
           v.path);
  }
  const bool exr = out.format == ImageFormat::exr;
  // PNG's encoder settings and EXR's channels belong to their format only.
  for (const char* key : {"compression", "filter"})
    if (auto v = in[key]; v && out.format != ImageFormat::png)
      invalid(v.path + " applies to \"png\" output only", v.path);
  if (auto v = in["precision"]) {
    if (!exr) invalid(v.path + " applies to \"exr\" output only", v.path);
    out.exr_float = choice(v, "precision", kPrecisions);
  }
  if (auto v = in["depth"]) {
    out.depth = json_reader::boolean(v);
    if (out.depth && !exr)
      invalid(v.path + ": a depth channel is written to \"exr\" output only", v.path);
  }
  if (auto v = in["compression"])
    out.compression =
        v->is_string() ? choice(v, "compression", kCompressions) : integer_in(v, 0, 12);
  if (auto v = in["filter"]) out.filter = choice(v, "filter", kFilters);
  if (auto v = in["encoding"]) out.encoding = choice(v, "encoding", kEncodings);
  return out;
}
}  // namespace shadepipe::server::request_detail
