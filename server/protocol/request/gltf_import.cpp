// glTF import in a request (gltf_import.hpp): loading the assets through the library's
// guarded loader (with the server's limits and asset root, and the worker's cache), naming
// what they bring, and expanding their objects.
#include "protocol/request/gltf_import.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <optional>

#include "protocol/request/scene_sections.hpp"

namespace shadepipe::server::request_detail {

using json_reader::choice;
using json_reader::did_you_mean;
using json_reader::fail;
using json_reader::Fields;
using json_reader::in_quotes;
using json_reader::integer_in;
using json_reader::invalid;
using json_reader::quoted_list;
using json_reader::text;
using json_reader::wrong_type;

namespace {

constexpr std::array kGltfMeshFields{"gltf"sv, "scene"sv, "lights"sv};
constexpr std::array kGltfSourceFields{"blob"sv, "file"sv};

/// Loads the glTF asset an object's mesh names ({"gltf": {"blob": N} | {"file": PATH}}).
std::shared_ptr<const GltfScene> load_asset(const Field& mesh, const RequestLimits& limits,
                                            Blobs blobs, const ParseContext& context) {
  const Fields in(mesh, kGltfMeshFields);
  GltfOptions options;
  options.asset_root = context.asset_root;
  options.limits.max_bytes = limits.max_asset_bytes;
  options.limits.max_texture_bytes = limits.max_asset_bytes;  // decoded images, per asset
  options.decode_images = context.decode_images;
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
                 std::to_string(limits.max_asset_bytes) +
                 " per asset or file, and of decoded images per asset, --max-triangles " +
                 std::to_string(limits.max_triangles) + ", --max-objects " +
                 std::to_string(limits.max_objects) + ")";
    }
    fail(e.code, message, at.path);
  }
  return std::move(loaded.value());
}

}  // namespace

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
    for (const auto& [name, material] : scene.materials) {
      Material m = material;
      if (!m.diffuse_texture.empty()) m.diffuse_texture = prefix + m.diffuse_texture;
      out.materials.emplace(prefix + name, std::move(m));
    }
    for (const auto& [name, texture] : scene.textures) out.textures.emplace(prefix + name, texture);
    const auto lights = mesh->find("lights");
    const bool with_lights = lights == mesh->end() || lights->get<bool>();
    for (const std::string& w : scene.warnings) {
      // What is said of lights the request leaves out does not matter.
      if (!with_lights && w.starts_with("glTF /extensions/KHR_lights_punctual/lights/")) continue;
      out.warnings.push_back("object " + in_quotes(import.name) + " (" + element.path + "): " + w);
    }
    for (const GltfCamera& c : scene.cameras)
      out.cameras.emplace_back(prefix + c.name, place_camera(c.camera_data, import.transform));
    if (with_lights) {
      for (const GltfLight& l : scene.lights)
        out.lights.emplace_back(prefix + l.name, place_light(l.light_data, import.transform));
    }
    out.list.push_back(std::move(import));
  }
  return out;
}

std::vector<Object> expand_import(const Field& f, const Import& import, const Scene& scene) {
  const Fields in(f, kObjectFields);
  std::optional<std::string> material;
  if (auto v = in["material"]) material = material_name(v, scene);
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
}  // namespace shadepipe::server::request_detail
