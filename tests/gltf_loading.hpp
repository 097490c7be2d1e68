// load_gltf as the glTF tests call it: an accepted asset, or the error of a rejected one,
// with a test failure when the outcome is the other.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <utility>
#include <vector>

#include <shadepipe/gltf.hpp>

namespace shadepipe::testing {

inline GltfScene load_ok(const std::vector<std::uint8_t>& bytes, const GltfOptions& options = {}) {
  auto r = load_gltf(bytes, options);
  if (!r) {
    ADD_FAILURE() << "rejected: " << r.error().message;
    return {};
  }
  return std::move(r.value());
}

inline Error load_fail(const std::vector<std::uint8_t>& bytes, const GltfOptions& options = {}) {
  auto r = load_gltf(bytes, options);
  if (r) {
    ADD_FAILURE() << "accepted a bad asset";
    return {};
  }
  return r.error();
}

}  // namespace shadepipe::testing
