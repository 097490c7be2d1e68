// Turning untrusted request text into nlohmann::json without trusting it.
//
// nlohmann::json::parse alone is not enough at a service edge: it accepts duplicate keys
// (the last one silently wins), reports an overflowing number such as 1e400 as an exception
// with no location, and the documents it builds may nest as deep as the input does. This
// parser drives nlohmann's SAX interface instead (its parser is iterative, so deep input
// never recurses), builds the document itself, and stops at the first problem with an Error
// that says where it is.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>

namespace shadepipe {

/// Bounds on request text, enforced before and while parsing.
struct JsonLimits {
  std::size_t max_bytes = std::size_t{64} << 20;  ///< whole text, in bytes (64 MiB)
  int max_depth = 64;  ///< nested arrays and objects; a scalar has depth 0, `[]` depth 1
};

/// Parses one JSON value from `text`, which must be UTF-8 and hold nothing but that value
/// (surrounding whitespace is fine; a UTF-8 byte order mark is skipped).
///
/// Fails with:
/// - limit_exceeded when the text is longer than `limits.max_bytes` or nests deeper than
///   `limits.max_depth` (the path names the container that went too deep);
/// - invalid_request for invalid UTF-8 (the message gives the byte offset), malformed JSON
///   (line, column and byte offset), a key repeated within one object, or a number that
///   does not fit a double, such as 1e400 (the path is the JSON pointer the number would
///   have had). Numbers too small for a double (1e-400) quietly become 0.
Result<nlohmann::json> parse_json_text(std::string_view text, const JsonLimits& limits = {});

/// `pointer` extended by one reference token, with `~` and `/` in the token escaped as
/// RFC 6901 asks: pointer_append("/materials", "a/b") is "/materials/a~1b".
std::string pointer_append(std::string_view pointer, std::string_view token);

/// `pointer` extended by an array index: pointer_append("/lights", 2) is "/lights/2".
std::string pointer_append(std::string_view pointer, std::size_t index);

/// The byte offset of the first byte of `text` that is not part of well-formed UTF-8
/// (overlong forms, surrogates and code points past U+10FFFF are ill-formed), or
/// `text.size()` when all of it is well formed.
std::size_t first_invalid_utf8(std::string_view text);

}  // namespace shadepipe
