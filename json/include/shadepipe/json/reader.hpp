// Reading a JSON document field by field, each refusal naming the JSON pointer at fault.
//
// A request, a glTF document or a grading assignment has dozens to hundreds of places where
// a value can be refused. Rather than thread a Result through each of them, the readers here
// throw a JsonFailure, and the entry point that reads the document (parse_request, the glTF
// checks, load_assignment) catches it and returns its Error: a JsonFailure never crosses an
// entry point. Every reader gets the value together with its pointer (a Field), so each
// Error names the exact field; pointers of array elements are built only on failure, which
// keeps large arrays cheap.
//
// The readers grew up in three places that phrase the same check differently, and clients
// and tests rely on each phrasing. A Field carries the Wording of its reader:
// kRequestWording ("expected an object at /camera, got a string", "did you mean" hints),
// kPlainWording ("expected an object at /shaders", no hints) or kGltfWording
// ("/nodes/2/mesh: expected an integer, got a string", error code invalid_gltf).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>
#include <shadepipe/json/json_text.hpp>
#include <shadepipe/json/messages.hpp>

#pragma GCC visibility push(hidden)
namespace shadepipe::json_reader {

/// What every reader throws; caught where the document's reading began (catch_failure).
struct JsonFailure {
  Error error;
};

/// How a reader words its refusals.
struct Wording {
  ErrorCode code = ErrorCode::invalid_request;  ///< of every refusal the reader words
  /// Hints: "did you mean", keys quoted as JSON strings (in_quotes), ", got TYPE" after a
  /// type error. Without: keys in plain quotes, the list of known fields, no type named.
  bool detailed = true;
  bool path_first = false;  ///< "PATH: expected ...", not "expected ... at PATH"
  std::string_view root;    ///< how messages name the root pointer ""

  /// `path` for a message: the root's name when it is "".
  std::string place(const std::string& path) const;
  /// Throws "PATH PREDICATE" ("PATH: PREDICATE" when path_first) with `path` as its pointer.
  [[noreturn]] void refuse(std::string path, std::string_view predicate) const;
};

/// The request's readers (api/REQUEST.md).
inline constexpr Wording kRequestWording{ErrorCode::invalid_request, true, false, "the top level"};
/// The custom-shader and compare fields of a request, and grading assignments.
inline constexpr Wording kPlainWording{ErrorCode::invalid_request, false, false, ""};
/// The glTF checks: invalid_gltf, the glTF path first ("glTF" at the root).
inline constexpr Wording kGltfWording{ErrorCode::invalid_gltf, true, true, "glTF"};

/// Throws a JsonFailure with this Error.
[[noreturn]] void fail(ErrorCode code, std::string message, std::string path);

/// fail(ErrorCode::invalid_request, ...).
[[noreturn]] void invalid(std::string message, std::string path);

/// The entry point of a reading: `read()`'s value, or the Error of the JsonFailure it threw.
template <class F>
Result<std::invoke_result_t<F&>> catch_failure(F&& read) {
  try {
    return read();
  } catch (JsonFailure& failure) {
    return std::move(failure.error);
  }
}

/// One value of a document, its JSON pointer, and the Wording of its reader. An empty
/// Field (no value) stands for an absent member.
struct Field {
  const nlohmann::json* value = nullptr;
  std::string path;
  const Wording* wording = &kRequestWording;

  explicit operator bool() const { return value != nullptr; }
  const nlohmann::json& operator*() const { return *value; }
  const nlohmann::json* operator->() const { return value; }
  /// Element `i` of this array.
  Field element(std::size_t i) const {
    return Field{&(*value)[i], pointer_append(path, i), wording};
  }
  /// The value as JSON text, for messages.
  std::string dump() const { return value->dump(); }
  /// Throws "PATH PREDICATE" (see Wording::refuse).
  [[noreturn]] void refuse(std::string_view predicate) const { wording->refuse(path, predicate); }
};

/// The Field of `v` at `path`, read with kPlainWording.
inline Field plain_field(const nlohmann::json& v, std::string path) {
  return Field{&v, std::move(path), &kPlainWording};
}

/// Throws "expected EXPECTED at PATH, got TYPE" (as the Field's Wording words it).
[[noreturn]] void wrong_type(const Field& f, std::string_view expected);

/// Throws unless `f` is an object.
void expect_object(const Field& f);

/// A JSON object whose members must all be among `known` (its field table). An unknown
/// member fails with its pointer: "unknown field "shineness" at /materials/m; did you mean
/// "shininess"?", or without a close enough name (or hints), "; known fields: a, b, c".
class Fields {
 public:
  /// Checks that `f` is an object with known members only.
  Fields(const Field& f, std::span<const std::string_view> known);

  /// The member `key`, or an empty Field when it is absent.
  Field operator[](std::string_view key) const;
  bool has(std::string_view key) const { return object_->contains(key); }

 private:
  Field object_;
};

// ---- scalars -------------------------------------------------------------------------

/// A finite number.
double number(const Field& f);
/// A number > 0.
double positive(const Field& f);
/// A number >= 0.
double non_negative(const Field& f);
/// An integral number (64.0 is fine, 64.5 is not); values past the int64 range clamp to it,
/// which any range check then rejects.
std::int64_t integer(const Field& f);
/// An integer in [lo, hi] ("PATH must be between LO and HI, got VALUE").
int integer_in(const Field& f, std::int64_t lo, std::int64_t hi);
/// A string.
std::string text(const Field& f);
/// true or false.
bool boolean(const Field& f);

/// One name of a choice() and the value it stands for.
template <class E>
struct Choice {
  std::string_view name;
  E value;
};

/// Throws "unknown WHAT "S" at PATH (expected "a", "b" or "c")" with a hint.
[[noreturn]] void unknown_choice(const Field& f, std::string_view what, const std::string& s,
                                 std::span<const std::string_view> names);

/// A string naming one of `choices`; `what` names the kind in messages ("shading").
template <class E, std::size_t N>
E choice(const Field& f, std::string_view what, const std::array<Choice<E>, N>& choices) {
  const std::string s = text(f);
  std::array<std::string_view, N> names;
  for (std::size_t i = 0; i < N; ++i) {
    if (choices[i].name == s) return choices[i].value;
    names[i] = choices[i].name;
  }
  unknown_choice(f, what, s, names);
}

// ---- arrays --------------------------------------------------------------------------

/// An array of lo..hi finite numbers ("expected an array of 3 or 4 numbers at PATH").
std::vector<double> numbers(const Field& f, std::size_t lo, std::size_t hi);
/// An array of any number of finite numbers.
std::vector<double> number_array(const Field& f);

}  // namespace shadepipe::json_reader
#pragma GCC visibility pop
