// Near misses between GLSL names, for the "did you mean" hints of custom programs
// (api/SHADERS.md#warnings): a uniform or attribute that nothing binds is compared with the
// names shadepipe binds, and a request uniform the program does not declare with the ones it
// does. Names are folded first (lower case, underscores dropped), so that "uRotate" and
// "u_rotate" are the lecture's "urotate"; folded names that still differ may be a few typing
// slips apart, counted by the optimal string alignment distance (Damerau-Levenshtein where no
// character is edited twice).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace shadepipe::detail {

/// Insertions, deletions, substitutions and swaps of two neighbouring characters needed to
/// turn `a` into `b` (each counts 1; no character is edited twice).
std::size_t edit_distance(std::string_view a, std::string_view b);

/// `name` in lower case, without underscores.
std::string folded_name(std::string_view name);

/// Whether `name` is a near miss of `candidate`: a different name that is equal once both
/// are folded, or whose folded form is within one edit of the candidate's when the shorter
/// folded name has 4 or 5 characters, within two when it has 6 or more (shorter names are
/// near misses only when equal once folded).
bool near_miss(std::string_view name, std::string_view candidate);

/// The candidate `name` is the nearest miss of (fewest edits between the folded forms, the
/// first of equals), or nullopt when it is a near miss of none.
std::optional<std::string> nearest_miss(std::string_view name,
                                        std::span<const std::string> candidates);

}  // namespace shadepipe::detail
