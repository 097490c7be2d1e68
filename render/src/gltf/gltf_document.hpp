// The guarded front of tinygltf: bytes of a .gltf or .glb in, a tinygltf::Model out, or an
// Error naming the glTF path at fault.
//
// tinygltf 2.7.0 trusts its input (see api/REQUEST.md#safety-and-limits), so it only ever sees
// a document that has passed shadepipe's own checks: the GLB container is split and
// re-assembled by this code, the JSON is depth-checked as text and then checked field by
// field for everything tinygltf stores in an int or size_t or indexes with (so its casts
// are exact and no index it follows is out of range), buffer URIs obey the asset rules,
// and the sections a scene never draws (images, textures, samplers, animations, skins) are
// removed before tinygltf parses the rest. Files are opened only by the FsCallbacks here,
// beneath the asset root.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/gltf.hpp>

#include "gltf/asset_root.hpp"
#include "gltf/tinygltf.hpp"

// Hidden like tinygltf's own types, which Document holds.
#pragma GCC visibility push(hidden)
namespace shadepipe::gltf_detail {

struct Document {
  tinygltf::Model model;
  std::vector<FileStamp> files;  ///< external files read (for cache revalidation)
};

/// Checks, sanitises and parses the asset. `root` may be null (no asset root: file
/// references are refused with asset_denied).
Result<Document> parse_document(std::span<const std::uint8_t> bytes, const GltfOptions& options,
                                const AssetRoot* root);

/// The JSON nesting depth of `text` (arrays and objects; strings and escapes respected),
/// scanning no further than the first position deeper than `limit`.
int json_depth(std::string_view text, int limit);

}  // namespace shadepipe::gltf_detail
#pragma GCC visibility pop
