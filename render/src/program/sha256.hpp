// SHA-256 (FIPS 180-4), for cache keys that must not collide by accident: the program
// binary cache names its files by the digest of everything that went into a program. Not
// used for security decisions; a plain, portable implementation is enough.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace shadepipe::detail {

using Sha256Digest = std::array<std::uint8_t, 32>;

class Sha256 {
 public:
  Sha256();
  /// Feeds bytes; may be called any number of times.
  Sha256& update(const void* data, std::size_t size);
  Sha256& update(std::string_view text) { return update(text.data(), text.size()); }
  /// Feeds a length-prefixed field, so that ("ab", "c") and ("a", "bc") differ.
  Sha256& field(std::string_view text);
  /// The digest of everything fed. The object is spent afterwards.
  Sha256Digest finish();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t total_ = 0;
};

/// Lower-case hex of a digest (64 characters).
std::string to_hex(const Sha256Digest& digest);

}  // namespace shadepipe::detail
