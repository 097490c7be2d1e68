// The words of JSON error messages: type names, quoted values and lists, and "did you mean"
// hints. Shared by the readers (reader.hpp) and by callers that word a check of their own.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#pragma GCC visibility push(hidden)
namespace shadepipe::json_reader {

/// The kind of `v` for messages: "null", "a boolean", "a number", "a string", "an array",
/// "an object" (anything else: "binary data").
std::string_view type_name(const nlohmann::json& v);

/// `s` as a JSON string for messages; past 100 bytes cut (at a UTF-8 boundary) and marked
/// with "...". Invalid UTF-8 is replaced, not refused.
std::string in_quotes(std::string_view s);

/// `"a", "b" or "c"` (each name through in_quotes).
std::string quoted_list(std::span<const std::string_view> names);

/// Edit distance with adjacent transpositions (optimal string alignment): "shineness" is 1
/// from "shininess", "widht" 1 from "width".
std::size_t edit_distance(std::string_view a, std::string_view b);

/// `; did you mean "x"?` for the candidate closest to `word` within edit distance 2 (and
/// shorter than both words), or "" when none is that close.
std::string did_you_mean(std::string_view word, std::span<const std::string_view> candidates);

/// Shortest text that reads back as `x`; integral values without a trailing ".0".
std::string format_number(double x);

}  // namespace shadepipe::json_reader
#pragma GCC visibility pop
