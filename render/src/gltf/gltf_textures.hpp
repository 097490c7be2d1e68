// glTF base colour textures -> Scene textures: the images that materials' baseColorTexture
// references need are read (a bufferView, a data: URI, or a file beneath the asset root, by
// the same rules as buffers) and decoded as PNG within the asset's limits; samplers and
// KHR_texture_transform map onto Texture and Material fields. Images no material uses are
// never opened. What cannot be drawn (JPEG and other formats, other texture slots, other
// TEXCOORD sets) is noted, never dropped silently.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <shadepipe/gltf.hpp>

#include "gltf/asset_root.hpp"
#include "gltf/gltf_document.hpp"

#pragma GCC visibility push(hidden)
namespace shadepipe::gltf_detail {

/// Where image bytes may come from, and what they may cost.
struct ImageAccess {
  const AssetRoot* root = nullptr;  ///< null: file references are refused (asset_denied)
  std::string base_dir;             ///< the asset's directory beneath the root
  const GltfLimits* limits = nullptr;
  std::vector<FileStamp>* files = nullptr;  ///< every file read is added (cache revalidation)
  bool decode = true;  ///< false: PNG headers checked (and counted) only; Texture::image null
};

/// Adds to `scene.textures` the textures of the materials' base colour textures, keyed by
/// `texture_names` (the textures' segment names), and points each material (named by
/// `material_names`, already in scene.materials) at its texture and transform. Adds a note
/// for everything left out. Throws json_reader::JsonFailure: invalid_gltf (an image that is
/// a PNG but does not decode, a bufferView out of range, a data: URI that is not base64),
/// asset_denied, io_error or limit_exceeded (GltfLimits::max_texture_bytes, max_bytes).
void attach_textures(const Document& doc, const std::vector<std::string>& material_names,
                     const std::vector<std::string>& texture_names, const ImageAccess& access,
                     GltfScene& scene, std::vector<Note>& notes);

/// Bytes of a strict base64 text (RFC 4648 alphabet, '=' padding only at the end); nullopt
/// when it is not one.
std::optional<std::vector<std::uint8_t>> decode_base64(std::string_view text);

}  // namespace shadepipe::gltf_detail
#pragma GCC visibility pop
