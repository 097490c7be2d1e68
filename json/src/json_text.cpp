#include <shadepipe/json/json_text.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace shadepipe {

std::string pointer_append(std::string_view pointer, std::string_view token) {
  std::string out;
  out.reserve(pointer.size() + token.size() + 1);
  out.append(pointer);
  out.push_back('/');
  for (const char c : token) {
    if (c == '~') {
      out.append("~0");
    } else if (c == '/') {
      out.append("~1");
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::string pointer_append(std::string_view pointer, std::size_t index) {
  std::string out(pointer);
  out.push_back('/');
  out.append(std::to_string(index));
  return out;
}

std::size_t first_invalid_utf8(std::string_view text) {
  // Table 3-7 of the Unicode standard: the well-formed byte sequences.
  const auto byte = [&](std::size_t i) { return static_cast<std::uint8_t>(text[i]); };
  const auto in = [](std::uint8_t b, std::uint8_t lo, std::uint8_t hi) {
    return b >= lo && b <= hi;
  };
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const std::uint8_t b0 = byte(i);
    if (b0 < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    std::uint8_t lo = 0x80;  // allowed range of the second byte
    std::uint8_t hi = 0xBF;
    if (in(b0, 0xC2, 0xDF)) {
      len = 2;
    } else if (in(b0, 0xE0, 0xEF)) {
      len = 3;
      if (b0 == 0xE0) lo = 0xA0;  // no overlong forms
      if (b0 == 0xED) hi = 0x9F;  // no UTF-16 surrogates
    } else if (in(b0, 0xF0, 0xF4)) {
      len = 4;
      if (b0 == 0xF0) lo = 0x90;  // no overlong forms
      if (b0 == 0xF4) hi = 0x8F;  // nothing past U+10FFFF
    } else {
      return i;
    }
    if (i + len > n || !in(byte(i + 1), lo, hi)) return i;
    for (std::size_t k = 2; k < len; ++k)
      if (!in(byte(i + k), 0x80, 0xBF)) return i;
    i += len;
  }
  return n;
}

namespace {

using nlohmann::json;

/// Builds the document from SAX events, like nlohmann's own DOM parser, and adds the checks
/// it lacks: nesting depth, duplicate keys, and a JSON pointer for every error.
class DomBuilder final : public nlohmann::json_sax<json> {
 public:
  explicit DomBuilder(const JsonLimits& limits) : limits_(limits) {}

  bool null() override { return add(json(nullptr)); }
  bool boolean(bool value) override { return add(json(value)); }
  bool number_integer(number_integer_t value) override { return add(json(value)); }
  bool number_unsigned(number_unsigned_t value) override { return add(json(value)); }
  bool number_float(number_float_t value, const string_t& /*text*/) override {
    return add(json(value));
  }
  bool string(string_t& value) override { return add(json(std::move(value))); }
  bool binary(binary_t& value) override { return add(json::binary(std::move(value))); }

  bool start_object(std::size_t /*elements*/) override { return open(json::object()); }
  bool start_array(std::size_t /*elements*/) override { return open(json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& name) override {
    Frame& top = stack_.back();
    if (top.container->contains(name)) {
      std::string path = pointer(stack_.size() - 1);
      const std::string where = path.empty() ? "the top level" : path;
      error_ = make_error(ErrorCode::invalid_request,
                          "duplicate key \"" + name + "\" in the object at " + where,
                          pointer_append(path, name));
      return false;
    }
    top.slot = &(*top.container)[name];
    top.key = std::move(name);
    return true;
  }

  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    if (ex.id == 406) {  // out_of_range.406: a number too large for a double
      std::string path = pointer();
      const std::string where = path.empty() ? "the top level" : path;
      error_ = make_error(
          ErrorCode::invalid_request,
          "number " + last_token + " at " + where + " is not finite (it does not fit a double)",
          std::move(path));
      return false;
    }
    std::string what = ex.what();
    // Drop nlohmann's "[json.exception.parse_error.101] " prefix: it is noise to a client.
    if (const auto end = what.find("] ");
        what.starts_with("[json.exception.") && end != std::string::npos) {
      what.erase(0, end + 2);
    }
    error_ = make_error(ErrorCode::invalid_request,
                        "malformed JSON: " + what + " (byte offset " +
                            std::to_string(position == 0 ? 0 : position - 1) + ")");
    return false;
  }

  json take_result() { return std::move(root_); }
  Error take_error() {
    return error_ ? std::move(*error_) : make_error(ErrorCode::internal, "JSON parser stopped");
  }

 private:
  struct Frame {
    json* container = nullptr;
    json* slot = nullptr;  ///< objects: where the value of the last key goes
    std::string key;       ///< objects: the last key
  };

  /// Stores a value where the parser is: the root, the next array element, or the slot of
  /// the last key. Returns the stored value.
  json* place(json value) {
    if (stack_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    Frame& top = stack_.back();
    if (top.container->is_array()) {
      top.container->push_back(std::move(value));
      return &top.container->back();
    }
    *top.slot = std::move(value);
    return top.slot;
  }

  bool add(json value) {
    place(std::move(value));
    return true;
  }

  bool open(json container) {
    if (stack_.size() >= static_cast<std::size_t>(limits_.max_depth)) {
      std::string path = pointer();
      const std::string where = path.empty() ? "the top level" : path;
      error_ =
          make_error(ErrorCode::limit_exceeded,
                     "JSON nests deeper than the limit of " + std::to_string(limits_.max_depth) +
                         " levels at " + where + " (the server's --max-json-depth)",
                     std::move(path));
      return false;
    }
    // Pointers into the document stay valid: an array only grows after its open element
    // (the one on top of the stack) is closed, and object members never move.
    stack_.push_back(Frame{place(std::move(container)), nullptr, {}});
    return true;
  }

  bool close() {
    stack_.pop_back();
    return true;
  }

  /// The JSON pointer of the value being parsed now, or with `levels` below the stack's
  /// size, of the open container at that depth (computed only for errors).
  std::string pointer() const { return pointer(stack_.size()); }
  std::string pointer(std::size_t levels) const {
    std::string out;
    for (std::size_t i = 0; i < levels; ++i) {
      const Frame& f = stack_[i];
      if (f.container->is_object()) {
        out = pointer_append(out, f.key);
      } else {
        // An open container below the top is already its parent's last element; on top,
        // the value being parsed would be the next one.
        const std::size_t size = f.container->size();
        out = pointer_append(out, i + 1 < stack_.size() ? size - 1 : size);
      }
    }
    return out;
  }

  const JsonLimits& limits_;
  json root_;
  std::vector<Frame> stack_;
  std::optional<Error> error_;
};

}  // namespace

Result<nlohmann::json> parse_json_text(std::string_view text, const JsonLimits& limits) {
  if (text.size() > limits.max_bytes) {
    return make_error(ErrorCode::limit_exceeded, "request is " + std::to_string(text.size()) +
                                                     " bytes, over the limit of " +
                                                     std::to_string(limits.max_bytes) +
                                                     " bytes (the server's --max-request-bytes)");
  }
  if (const std::size_t bad = first_invalid_utf8(text); bad != text.size()) {
    return make_error(ErrorCode::invalid_request,
                      "request is not valid UTF-8: ill-formed byte sequence at byte offset " +
                          std::to_string(bad));
  }
  DomBuilder builder(limits);
  if (!json::sax_parse(text.begin(), text.end(), &builder)) return builder.take_error();
  return builder.take_result();
}

}  // namespace shadepipe
