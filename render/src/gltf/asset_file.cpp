// read_asset_file (shadepipe/asset_file.hpp): AssetRoot, opened for one read.
#include <shadepipe/asset_file.hpp>

#include "gltf/asset_root.hpp"

namespace shadepipe {

Result<std::vector<std::uint8_t>> read_asset_file(const std::string& asset_root,
                                                  std::string_view relative,
                                                  std::size_t max_bytes) {
  auto root = AssetRoot::open(asset_root);
  if (!root) return root.error();
  return root->read(relative, max_bytes);
}

}  // namespace shadepipe
