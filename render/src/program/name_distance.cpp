// Near misses between GLSL names (name_distance.hpp).
#include "program/name_distance.hpp"

#include <algorithm>
#include <cctype>
#include <vector>

namespace shadepipe::detail {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Three rows of the dynamic programme: the swap looks two rows back.
  const std::size_t n = b.size();
  std::vector<std::size_t> before(n + 1), previous(n + 1), row(n + 1);
  for (std::size_t j = 0; j <= n; ++j) previous[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    row[0] = i;
    for (std::size_t j = 1; j <= n; ++j) {
      const std::size_t substitution = previous[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      row[j] = std::min({previous[j] + 1, row[j - 1] + 1, substitution});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        row[j] = std::min(row[j], before[j - 2] + 1);
    }
    std::swap(before, previous);
    std::swap(previous, row);
  }
  return previous[n];
}

std::string folded_name(std::string_view name) {
  std::string out;
  out.reserve(name.size());
  for (char c : name)
    if (c != '_') out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  return out;
}

namespace {

/// The edits a near miss may have, or nullopt when `name` is none of `candidate`'s.
std::optional<std::size_t> miss_distance(std::string_view name, std::string_view candidate) {
  if (name == candidate) return std::nullopt;
  const std::string a = folded_name(name), b = folded_name(candidate);
  if (a == b) return 0;
  const std::size_t shorter = std::min(a.size(), b.size());
  const std::size_t allowed = shorter >= 6 ? 2 : shorter >= 4 ? 1 : 0;
  if (allowed == 0 || std::max(a.size(), b.size()) - shorter > allowed) return std::nullopt;
  const std::size_t d = edit_distance(a, b);
  if (d > allowed) return std::nullopt;
  return d;
}

}  // namespace

bool near_miss(std::string_view name, std::string_view candidate) {
  return miss_distance(name, candidate).has_value();
}

std::optional<std::string> nearest_miss(std::string_view name,
                                        std::span<const std::string> candidates) {
  std::optional<std::string> best;
  std::size_t best_distance = 0;
  for (const std::string& c : candidates) {
    const auto d = miss_distance(name, c);
    if (d && (!best || *d < best_distance)) {
      best = c;
      best_distance = *d;
    }
  }
  return best;
}

}  // namespace shadepipe::detail
