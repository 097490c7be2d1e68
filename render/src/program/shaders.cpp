// Custom shader helpers that need no GL: reading a source's #version directive (to choose
// the context profile) and turning a driver's info log into located diagnostics. Both are
// hand-written scanners rather than regular expressions: a student's source or a driver's
// log can be long, and std::regex recurses per character.
#include <shadepipe/shader_diagnostics.hpp>
#include <shadepipe/shaders.hpp>

#include <cctype>
#include <charconv>
#include <string>

namespace shadepipe {

std::string CustomShaders::attribute(VertexSemantic semantic) const {
  if (auto it = attributes.find(semantic); it != attributes.end()) return it->second;
  switch (semantic) {
    case VertexSemantic::position:
      return "aPosition";
    case VertexSemantic::normal:
      return "aNormal";
    case VertexSemantic::color:
      return "aColor";
    case VertexSemantic::texcoord:
      return "aTexCoord";
  }
  return {};
}

namespace {

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

}  // namespace

GlslVersion glsl_version(std::string_view s) {
  GlslVersion v;
  std::size_t i = 0;
  int line = 1;
  // Skip white space, comments and line continuations up to the first token.
  while (i < s.size()) {
    if (s[i] == '\n') {
      ++line;
      ++i;
    } else if (is_space(s[i])) {
      ++i;
    } else if (s[i] == '\\' && i + 1 < s.size() && s[i + 1] == '\n') {
      i += 2;
      ++line;
    } else if (s.substr(i, 2) == "//") {
      while (i < s.size() && s[i] != '\n') ++i;
    } else if (s.substr(i, 2) == "/*") {
      i += 2;
      while (i < s.size() && s.substr(i, 2) != "*/") {
        if (s[i] == '\n') ++line;
        ++i;
      }
      i = std::min(s.size(), i + 2);
    } else {
      break;
    }
  }
  if (i >= s.size() || s[i] != '#') return v;
  ++i;
  while (i < s.size() && is_space(s[i])) ++i;
  if (s.substr(i, 7) != "version") return v;
  i += 7;
  const std::size_t end = s.find('\n', i);
  const std::string_view rest = s.substr(i, end == std::string_view::npos ? s.npos : end - i);
  std::size_t k = 0;
  while (k < rest.size() && is_space(rest[k])) ++k;
  int number = 0;
  const auto [p, ec] = std::from_chars(rest.data() + k, rest.data() + rest.size(), number);
  if (ec != std::errc()) return v;
  v.number = number;
  v.explicit_directive = true;
  v.line = line;
  std::string_view profile = rest.substr(static_cast<std::size_t>(p - rest.data()));
  while (!profile.empty() && is_space(profile.front())) profile.remove_prefix(1);
  const std::string_view word = profile.substr(0, profile.find_first_of(" \t\r/"));
  v.es = number == 100 || word == "es";
  v.compatibility = word == "compatibility";
  return v;
}

GlProfile required_profile(std::string_view source) {
  const GlslVersion v = glsl_version(source);
  if (v.es) return GlProfile::core;
  if (v.compatibility || v.number < 140) return GlProfile::compatibility;
  return GlProfile::core;
}

GlProfile required_profile(const CustomShaders& shaders) {
  return required_profile(shaders.vertex) == GlProfile::compatibility ||
                 required_profile(shaders.fragment) == GlProfile::compatibility
             ? GlProfile::compatibility
             : GlProfile::core;
}

namespace {

/// Reads digits at s[i...]; advances i. -1 when there are none.
int read_int(std::string_view s, std::size_t& i) {
  int value = 0;
  const auto [p, ec] = std::from_chars(s.data() + i, s.data() + s.size(), value);
  if (ec != std::errc() || p == s.data() + i) return -1;
  i = static_cast<std::size_t>(p - s.data());
  return value;
}

bool eat(std::string_view s, std::size_t& i, std::string_view token) {
  if (s.substr(i, token.size()) != token) return false;
  i += token.size();
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (is_space(s.front()) || s.front() == '\n')) s.remove_prefix(1);
  while (!s.empty() && (is_space(s.back()) || s.back() == '\n')) s.remove_suffix(1);
  return s;
}

/// After a location: "[preprocessor ]error: message" or "warning C7050: message".
bool read_severity(std::string_view s, std::size_t& i, ShaderDiagnostic& d) {
  while (i < s.size() && is_space(s[i])) ++i;
  std::size_t colon = s.find(':', i);
  if (colon == std::string_view::npos) return false;
  std::string_view head = s.substr(i, colon - i);
  std::string lower(head);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower.find("error") != std::string::npos)
    d.severity = "error";
  else if (lower.find("warning") != std::string::npos)
    d.severity = "warning";
  else
    return false;
  d.message = std::string(trim(s.substr(colon + 1)));
  return true;
}

/// One line of a log in one of the known forms; false when it is in none.
bool parse_line(std::string_view s, ShaderDiagnostic& d) {
  std::size_t i = 0;
  // glslang / AMD / Intel: "ERROR: 0:12: message"
  for (std::string_view prefix : {"ERROR:", "WARNING:"}) {
    std::size_t k = 0;
    if (!eat(s, k, prefix)) continue;
    while (k < s.size() && is_space(s[k])) ++k;
    if (read_int(s, k) < 0 || !eat(s, k, ":")) return false;
    const int line = read_int(s, k);
    if (line < 0 || !eat(s, k, ":")) return false;
    d.line = line;
    d.severity = prefix[0] == 'E' ? "error" : "warning";
    d.message = std::string(trim(s.substr(k)));
    return true;
  }
  if (read_int(s, i) < 0) return false;
  if (eat(s, i, ":")) {
    // Mesa: "0:12(5): error: message"
    const int line = read_int(s, i);
    if (line < 0) return false;
    d.line = line;
    if (eat(s, i, "(")) {
      d.column = std::max(read_int(s, i), 0);
      if (!eat(s, i, ")")) return false;
    }
    if (!eat(s, i, ":")) return false;
    return read_severity(s, i, d);
  }
  if (eat(s, i, "(")) {
    // NVIDIA: "0(12) : error C0000: message"
    const int line = read_int(s, i);
    if (line < 0 || !eat(s, i, ")")) return false;
    d.line = line;
    while (i < s.size() && is_space(s[i])) ++i;
    if (!eat(s, i, ":")) return false;
    return read_severity(s, i, d);
  }
  return false;
}

}  // namespace

std::vector<ShaderDiagnostic> parse_info_log(std::string_view log, int line_offset) {
  std::vector<ShaderDiagnostic> out;
  std::size_t start = 0;
  while (start < log.size()) {
    std::size_t end = log.find('\n', start);
    if (end == std::string_view::npos) end = log.size();
    const std::string_view line = trim(log.substr(start, end - start));
    start = end + 1;
    if (line.empty()) continue;
    ShaderDiagnostic d;
    if (parse_line(line, d)) {
      if (d.line > 0) d.line = d.line - line_offset > 0 ? d.line - line_offset : 0;
      if (d.line == 0) d.column = 0;
    } else {
      d = ShaderDiagnostic{};
      std::string lower(line);
      for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (lower.find("warning") != std::string::npos && lower.find("error") == std::string::npos)
        d.severity = "warning";
      std::string_view message = line;
      if (message.starts_with("error:")) message.remove_prefix(6);
      d.message = std::string(trim(message));
    }
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace shadepipe
