#include <shadepipe/json/messages.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace shadepipe::json_reader {

using nlohmann::json;

std::string_view type_name(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "a number";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    case json::value_t::binary:
    case json::value_t::discarded:
      break;
  }
  return "binary data";
}

std::string in_quotes(std::string_view s) {
  constexpr std::size_t kShown = 100;
  // Replace, not throw, on invalid UTF-8: a json built in C++ need not have come from text.
  const auto dump = [](std::string_view t) {
    return json(t).dump(-1, ' ', false, json::error_handler_t::replace);
  };
  if (s.size() <= kShown) return dump(s);
  std::size_t cut = kShown;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return dump(s.substr(0, cut)) + "...";
}

std::string quoted_list(std::span<const std::string_view> names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? " or " : ", ";
    out += in_quotes(names[i]);
  }
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size();
  const std::size_t m = b.size();
  std::vector<std::size_t> d((n + 1) * (m + 1));
  const auto at = [&](std::size_t i, std::size_t k) -> std::size_t& { return d[i * (m + 1) + k]; };
  for (std::size_t i = 0; i <= n; ++i) at(i, 0) = i;
  for (std::size_t k = 0; k <= m; ++k) at(0, k) = k;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t k = 1; k <= m; ++k) {
      const std::size_t cost = a[i - 1] == b[k - 1] ? 0 : 1;
      at(i, k) = std::min({at(i - 1, k) + 1, at(i, k - 1) + 1, at(i - 1, k - 1) + cost});
      if (i > 1 && k > 1 && a[i - 1] == b[k - 2] && a[i - 2] == b[k - 1])
        at(i, k) = std::min(at(i, k), at(i - 2, k - 2) + 1);
    }
  }
  return at(n, m);
}

std::string did_you_mean(std::string_view word, std::span<const std::string_view> candidates) {
  std::string_view best;
  std::size_t best_distance = 3;
  for (const std::string_view c : candidates) {
    // Lengths alone rule out most candidates, and keep a huge key from costing n * m.
    if (std::max(word.size(), c.size()) - std::min(word.size(), c.size()) >= best_distance)
      continue;
    const std::size_t dist = edit_distance(word, c);
    if (dist < best_distance && dist < std::max(word.size(), c.size())) {
      best = c;
      best_distance = dist;
    }
  }
  return best.empty() ? std::string() : "; did you mean " + in_quotes(best) + "?";
}

std::string format_number(double x) {
  if (std::abs(x) < 1e15 && std::floor(x) == x) return std::to_string(static_cast<std::int64_t>(x));
  return json(x).dump();
}

}  // namespace shadepipe::json_reader
