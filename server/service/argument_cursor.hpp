// ArgumentCursor: the one walk over a command's arguments. Every command (render, info,
// serve, compare, grade) and the common options read `--flag VALUE` through it, so that a
// missing or malformed value is reported in the same words everywhere:
// `--max-width needs a value`, `--max-width needs a positive integer, got "abc"`.
#pragma once

#include <charconv>
#include <concepts>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

namespace shadepipe::server {

/// Walks a command's arguments in order. next() takes one argument (a flag or a positional
/// one); a flag that takes a value then reads the argument after it with value() or one of
/// the typed readers. A value is always the next argument (`--max-width 100`);
/// `--max-width=100` is one argument and no known flag. A reader that fails records the
/// message the command prints (error()) and returns false; the command stops at the first.
class ArgumentCursor {
 public:
  explicit ArgumentCursor(std::span<char* const> args) : args_(args) {}

  /// Whether every argument has been taken.
  bool done() const { return next_ >= args_.size(); }

  /// Takes the next argument and returns it. Requires !done().
  std::string_view next() { return flag_ = args_[next_++]; }

  /// The argument next() returned last: the flag whose value the readers read.
  std::string_view flag() const { return flag_; }

  /// Takes the argument after flag() as its value. When there is none, records
  /// "FLAG needs NEED" ("a value" unless the flag names what it takes, e.g. "a file name").
  std::optional<std::string_view> value(std::string_view need = "a value") {
    if (done()) {
      fail(std::string(flag_) + " needs " + std::string(need));
      return std::nullopt;
    }
    return std::string_view(args_[next_++]);
  }

  /// Reads the value as what `parse` (a std::optional of something `out` takes, from a
  /// std::string_view) makes of it; when it makes nothing, records
  /// "FLAG needs NEED, got "VALUE"" and leaves `out` alone.
  template <class Out, class Parse>
  bool read(Out& out, std::string_view need, Parse parse) {
    const std::optional<std::string_view> v = value();
    if (!v) return false;
    if (const auto parsed = parse(*v)) {
      out = *parsed;
      return true;
    }
    fail(std::string(flag_) + " needs " + std::string(need) + ", got \"" + std::string(*v) + "\"");
    return false;
  }

  /// Reads the value as a decimal integer of type T (digits, optionally after a `-`; no
  /// blanks, no `+`, nothing after) from `min` to `max`; `need` says so in the message.
  template <std::integral T>
  bool integer(T& out, T min, std::string_view need, T max = std::numeric_limits<T>::max()) {
    return read(out, need, [min, max](std::string_view v) -> std::optional<T> {
      T n{};
      const char* end = v.data() + v.size();
      const auto [p, ec] = std::from_chars(v.data(), end, n);
      if (ec != std::errc() || p != end || n < min || n > max) return std::nullopt;
      return n;
    });
  }

  /// Records `message` as the error (a command's own check of a value it has read).
  void fail(std::string message) { error_ = std::move(message); }

  /// Whether a reader (or fail()) recorded an error.
  bool failed() const { return !error_.empty(); }

  /// The recorded error message; empty when none.
  const std::string& error() const { return error_; }

 private:
  std::span<char* const> args_;
  std::size_t next_ = 0;
  std::string_view flag_;
  std::string error_;
};

}  // namespace shadepipe::server
