// Unit tier: the SHA-256 that names the shader cache's files, against the FIPS 180-4 /
// NIST example digests, fed whole and in awkward pieces.
#include <gtest/gtest.h>

#include <string>

#include "program/sha256.hpp"

namespace shadepipe::detail {
namespace {

std::string digest_of(std::string_view text) {
  return to_hex(Sha256().update(text).finish());
}

TEST(Sha256, MatchesTheStandardVectors) {
  EXPECT_EQ(digest_of(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(digest_of("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(digest_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(digest_of(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, PiecesGiveTheSameDigestAsTheWhole) {
  std::string text;
  for (int i = 0; i < 300; ++i) text += static_cast<char>('a' + i % 26);
  const std::string whole = digest_of(text);
  for (std::size_t piece : {1u, 3u, 55u, 63u, 64u, 65u, 128u}) {
    Sha256 h;
    for (std::size_t at = 0; at < text.size(); at += piece)
      h.update(std::string_view(text).substr(at, piece));
    EXPECT_EQ(to_hex(h.finish()), whole) << "pieces of " << piece;
  }
}

TEST(Sha256, FieldsAreLengthPrefixed) {
  const auto fields = [](std::string_view a, std::string_view b) {
    return to_hex(Sha256().field(a).field(b).finish());
  };
  EXPECT_NE(fields("ab", "c"), fields("a", "bc"));
  EXPECT_EQ(fields("ab", "c"), fields("ab", "c"));
}

}  // namespace
}  // namespace shadepipe::detail
