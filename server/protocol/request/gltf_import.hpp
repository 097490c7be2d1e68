// glTF import in a request (api/REQUEST.md, "glTF"): the assets that objects' meshes name,
// loaded before the rest of the request, since the materials, lights and cameras they bring
// can be overridden or chosen by name; and the scene objects each such object expands into.
// Private to the request parser (request.cpp).
//
// Every function here throws json_reader::JsonFailure, which parse_request catches.
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <shadepipe/gltf.hpp>
#include <shadepipe/json/reader.hpp>
#include <shadepipe/scene.hpp>

#include "protocol/request.hpp"

namespace shadepipe::server::request_detail {

/// A glTF asset an object's mesh names. Assets are loaded before the rest of the request,
/// since the materials, lights and cameras they bring can be overridden or chosen by name.
struct Import {
  std::size_t object = 0;     ///< index in "objects"
  std::string name;           ///< the object's name (default: its index): prefix of all it brings
  glm::dmat4 transform{1.0};  ///< the object's transform, applied to the whole asset
  std::shared_ptr<const GltfScene> scene;
};

/// The request's glTF assets and what they bring, named "NAME/..." after their objects.
struct Imports {
  std::vector<Import> list;
  std::map<std::string, Material> materials;  ///< "NAME/MATERIAL" (textures renamed to match)
  std::map<std::string, Texture> textures;    ///< "NAME/TEXTURE": the assets' base colour textures
  std::vector<std::pair<std::string, Light>> lights;    ///< "NAME/NODE", placed in the world
  std::vector<std::pair<std::string, Camera>> cameras;  ///< "NAME/NODE", placed in the world
  /// What the assets have that is not drawn (GltfScene::warnings), each prefixed with its
  /// object: `object "duck" (/objects/0): glTF /animations/0: ...`.
  std::vector<std::string> warnings;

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

/// Every object of "objects" whose mesh is a glTF asset, loaded, with what it brings named
/// and placed. `objects` may be empty (no "objects").
Imports load_imports(const json_reader::Field& objects, const RequestLimits& limits, Blobs blobs,
                     const ParseContext& context);

/// The scene objects of a glTF object: one per primitive instance, "NAME/NODE/PRIMITIVE".
/// The object's material (when given) replaces the asset's on every primitive; its
/// transform places the whole asset.
std::vector<Object> expand_import(const json_reader::Field& f, const Import& import,
                                  const Scene& scene);

/// "camera": {"gltf": ...}: a camera of the request's glTF assets, by index or name.
Camera gltf_camera(const json_reader::Field& f, const Imports& imports);

/// Names under "NAME/" of a glTF object belong to its asset: a request that names one the
/// asset does not have (`key` at `path`, a `what` such as "material", with the asset's
/// `known` names) has a typo, not a new entry, and fails.
void check_imported_name(const std::string& key, const std::string& path, const Imports& imports,
                         std::string_view what, const std::vector<std::string_view>& known);

}  // namespace shadepipe::server::request_detail
