#include <shadepipe/json/reader.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace shadepipe::json_reader {

using nlohmann::json;

namespace {

/// "BODY at PATH" or, when the Wording puts the path first, "PATH: BODY"; then `detail`.
/// `path` is the Error's pointer.
[[noreturn]] void fail_at(const Field& f, std::string_view body, std::string_view detail,
                          std::string path) {
  const Wording& w = *f.wording;
  std::string message = w.path_first ? w.place(f.path) + ": " + std::string(body)
                                     : std::string(body) + " at " + w.place(f.path);
  message += detail;
  fail(w.code, std::move(message), std::move(path));
}

std::string count_text(std::size_t lo, std::size_t hi) {
  if (lo == hi) return std::to_string(lo);
  if (hi == lo + 1) return std::to_string(lo) + " or " + std::to_string(hi);
  return std::to_string(lo) + " to " + std::to_string(hi);
}

}  // namespace

std::string Wording::place(const std::string& path) const {
  return path.empty() ? std::string(root) : path;
}

void Wording::refuse(std::string path, std::string_view predicate) const {
  std::string message = place(path) + (path_first ? ": " : " ") + std::string(predicate);
  fail(code, std::move(message), std::move(path));
}

void fail(ErrorCode code, std::string message, std::string path) {
  throw JsonFailure{make_error(code, std::move(message), std::move(path))};
}

void invalid(std::string message, std::string path) {
  fail(ErrorCode::invalid_request, std::move(message), std::move(path));
}

void wrong_type(const Field& f, std::string_view expected) {
  const std::string got =
      f.wording->detailed ? ", got " + std::string(type_name(*f)) : std::string();
  fail_at(f, "expected " + std::string(expected), got, f.path);
}

void expect_object(const Field& f) {
  if (!f->is_object()) wrong_type(f, "an object");
}

Fields::Fields(const Field& f, std::span<const std::string_view> known) : object_(f) {
  expect_object(f);
  const bool detailed = f.wording->detailed;
  for (const auto& item : f->items()) {
    const std::string& key = item.key();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string detail = detailed ? did_you_mean(key, known) : std::string();
    if (detail.empty()) {
      detail = "; known fields: ";
      for (std::size_t i = 0; i < known.size(); ++i) {
        if (i > 0) detail += ", ";
        detail += known[i];
      }
    }
    const std::string name = detailed ? in_quotes(key) : "\"" + key + "\"";
    fail_at(f, "unknown field " + name, detail, pointer_append(f.path, key));
  }
}

Field Fields::operator[](std::string_view key) const {
  const auto it = object_->find(key);
  if (it == object_->end()) return Field{nullptr, {}, object_.wording};
  return Field{&*it, pointer_append(object_.path, key), object_.wording};
}

// ---- scalars -------------------------------------------------------------------------

double number(const Field& f) {
  if (!f->is_number()) wrong_type(f, "a number");
  const double x = f->get<double>();
  if (!std::isfinite(x)) f.refuse("is not a finite number");
  return x;
}

double positive(const Field& f) {
  const double x = number(f);
  if (!(x > 0.0)) f.refuse("must be greater than 0, got " + f.dump());
  return x;
}

double non_negative(const Field& f) {
  const double x = number(f);
  if (!(x >= 0.0)) f.refuse("must be non-negative, got " + f.dump());
  return x;
}

std::int64_t integer(const Field& f) {
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  if (f->is_number_unsigned()) {
    const auto u = f->get<std::uint64_t>();
    return u > static_cast<std::uint64_t>(kMax) ? kMax : static_cast<std::int64_t>(u);
  }
  if (f->is_number_integer()) return f->get<std::int64_t>();
  if (!f->is_number()) wrong_type(f, "an integer");
  const double x = number(f);
  if (std::floor(x) != x) fail_at(f, "expected an integer", ", got " + f.dump(), f.path);
  if (x >= 9.2e18) return kMax;
  if (x <= -9.2e18) return -kMax;
  return static_cast<std::int64_t>(x);
}

int integer_in(const Field& f, std::int64_t lo, std::int64_t hi) {
  const std::int64_t x = integer(f);
  if (x < lo || x > hi) {
    f.refuse("must be between " + std::to_string(lo) + " and " + std::to_string(hi) + ", got " +
             f.dump());
  }
  return static_cast<int>(x);
}

std::string text(const Field& f) {
  if (!f->is_string()) wrong_type(f, "a string");
  return f->get<std::string>();
}

bool boolean(const Field& f) {
  if (!f->is_boolean()) wrong_type(f, "true or false");
  return f->get<bool>();
}

void unknown_choice(const Field& f, std::string_view what, const std::string& s,
                    std::span<const std::string_view> names) {
  fail_at(f, "unknown " + std::string(what) + " " + in_quotes(s),
          " (expected " + quoted_list(names) + ")" + did_you_mean(s, names), f.path);
}

// ---- arrays --------------------------------------------------------------------------

std::vector<double> numbers(const Field& f, std::size_t lo, std::size_t hi) {
  const std::string expected = "an array of " + count_text(lo, hi) + " numbers";
  if (!f->is_array()) wrong_type(f, expected);
  const std::size_t n = f->size();
  if (n < lo || n > hi) fail_at(f, "expected " + expected, ", got " + std::to_string(n), f.path);
  std::vector<double> out;
  out.reserve(n);
  for (const json& v : *f) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) number(f.element(out.size()));
    out.push_back(v.get<double>());
  }
  return out;
}

std::vector<double> number_array(const Field& f) {
  if (!f->is_array()) wrong_type(f, "an array of numbers");
  return numbers(f, 0, f->size());
}

}  // namespace shadepipe::json_reader
