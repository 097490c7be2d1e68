// The GLSL syntax scanner (glsl_syntax.hpp).
#include "program/glsl_syntax.hpp"

#include <algorithm>
#include <array>
#include <cctype>

namespace shadepipe::detail {

namespace {

bool is_identifier_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}

/// Identifiers, numbers and single punctuation characters, without comments and
/// preprocessor lines (a '#' first on its line, to its end, line continuations included).
std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  bool line_start = true;
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') {
      line_start = true;
      ++i;
    } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
      ++i;
    } else if (s.substr(i, 2) == "//") {
      while (i < s.size() && s[i] != '\n') ++i;
    } else if (s.substr(i, 2) == "/*") {
      const std::size_t end = s.find("*/", i + 2);
      i = end == std::string_view::npos ? s.size() : end + 2;
    } else if (c == '#' && line_start) {
      while (i < s.size() && !(s[i] == '\n' && s[i - 1] != '\\')) ++i;
    } else if (is_identifier_char(c)) {
      const std::size_t start = i;
      while (i < s.size() && (is_identifier_char(s[i]) || s[i] == '.') &&
             !(s[i] == '.' && !std::isdigit(static_cast<unsigned char>(s[start]))))
        ++i;
      out.push_back(s.substr(start, i - start));
      line_start = false;
    } else {
      out.push_back(s.substr(i, 1));
      line_start = false;
      ++i;
    }
  }
  return out;
}

bool is_identifier(std::string_view t) {
  return !t.empty() && (std::isalpha(static_cast<unsigned char>(t[0])) || t[0] == '_');
}

using namespace std::string_view_literals;

constexpr std::array kQualifiers{
    "in"sv,       "out"sv,      "inout"sv,    "attribute"sv, "varying"sv,
    "uniform"sv,  "const"sv,    "flat"sv,     "smooth"sv,    "noperspective"sv,
    "centroid"sv, "sample"sv,   "patch"sv,    "invariant"sv, "precise"sv,
    "highp"sv,    "mediump"sv,  "lowp"sv,     "buffer"sv,    "shared"sv,
    "coherent"sv, "volatile"sv, "restrict"sv, "readonly"sv,  "writeonly"sv};

bool is_qualifier(std::string_view t) {
  return std::find(kQualifiers.begin(), kQualifiers.end(), t) != kQualifiers.end();
}

/// A statement at global scope: the tokens up to its ';' or '{'.
struct Statement {
  std::vector<std::string_view> tokens;
  bool opens_block = false;  ///< ended by '{' (a function, struct or interface block)
};

std::vector<Statement> global_statements(const std::vector<std::string_view>& ts) {
  std::vector<Statement> out;
  Statement current;
  int depth = 0;
  for (std::string_view t : ts) {
    if (t == "{") {
      if (depth++ == 0) {
        current.opens_block = true;
        out.push_back(std::move(current));
        current = {};
      }
    } else if (t == "}") {
      depth = std::max(0, depth - 1);
    } else if (depth == 0) {
      if (t == ";") {
        if (!current.tokens.empty()) out.push_back(std::move(current));
        current = {};
      } else {
        current.tokens.push_back(t);
      }
    }
  }
  return out;
}

/// A declaration's qualifiers (layout(...) skipped) and the index of its first other token.
std::size_t qualifiers_end(const Statement& s, std::vector<std::string_view>& qualifiers) {
  std::size_t i = 0;
  const auto& t = s.tokens;
  while (i < t.size()) {
    if (t[i] == "layout" && i + 1 < t.size() && t[i + 1] == "(") {
      int parens = 0;
      for (++i; i < t.size(); ++i) {
        if (t[i] == "(") ++parens;
        if (t[i] == ")" && --parens == 0) break;
      }
      ++i;
    } else if (is_qualifier(t[i])) {
      qualifiers.push_back(t[i++]);
    } else {
      break;
    }
  }
  return i;
}

/// The declared names of a declaration `type name[, name...]` from token `i` (the type).
std::vector<std::string> declared_names(const Statement& s, std::size_t i) {
  std::vector<std::string> names;
  const auto& t = s.tokens;
  if (i >= t.size()) return names;
  ++i;  // the type
  bool expect_name = true;
  int nesting = 0;
  for (; i < t.size(); ++i) {
    if (t[i] == "(" || t[i] == "[") ++nesting;
    if (t[i] == ")" || t[i] == "]") --nesting;
    if (nesting > 0) continue;
    if (t[i] == ",") {
      expect_name = true;
    } else if (expect_name && is_identifier(t[i])) {
      names.emplace_back(t[i]);
      expect_name = false;
    }
  }
  return names;
}

bool has(const std::vector<std::string_view>& v, std::string_view x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

}  // namespace

std::vector<std::string> declared_vertex_inputs(std::string_view source) {
  std::vector<std::string> out;
  for (const Statement& s : global_statements(tokens(source))) {
    if (s.opens_block) continue;
    std::vector<std::string_view> qualifiers;
    const std::size_t type = qualifiers_end(s, qualifiers);
    if (!has(qualifiers, "in") && !has(qualifiers, "attribute")) continue;
    for (std::string& n : declared_names(s, type)) out.push_back(std::move(n));
  }
  return out;
}

bool multiplies(std::string_view source, std::string_view left, std::string_view right) {
  const std::vector<std::string_view> ts = tokens(source);
  for (std::size_t i = 0; i + 2 < ts.size(); ++i)
    if (ts[i] == left && ts[i + 1] == "*" && ts[i + 2] == right) return true;
  return false;
}

std::string SyntaxVersion::directive() const {
  if (es) return number > 110 ? "#version 300 es" : "#version 100";
  return "#version " + std::to_string(number);
}

SyntaxVersion syntax_version(std::string_view source, bool fragment) {
  SyntaxVersion v;
  bool precision = false, doubles = false;
  const auto need = [&](int number, std::string reason) {
    v.number = std::max(v.number, number);
    if (std::find(v.reasons.begin(), v.reasons.end(), reason) == v.reasons.end())
      v.reasons.push_back(std::move(reason));
  };
  const std::vector<std::string_view> ts = tokens(source);
  for (const Statement& s : global_statements(ts)) {
    if (!s.tokens.empty() && s.tokens.front() == "precision") precision = true;
    std::vector<std::string_view> qualifiers;
    qualifiers_end(s, qualifiers);
    if (fragment && has(qualifiers, "out")) need(130, "\"out\" fragment outputs");
    if (has(qualifiers, "in") || (!fragment && has(qualifiers, "out")))
      need(130, "\"in\"/\"out\" variables");
    if (s.opens_block && s.tokens.size() == 2 && s.tokens[0] == "uniform")
      need(140, "uniform blocks");
  }
  for (std::size_t i = 0; i < ts.size(); ++i) {
    const std::string_view t = ts[i];
    const bool call = i + 1 < ts.size() && ts[i + 1] == "(";
    if (t == "layout" && call) need(330, "layout qualifiers");
    if (t == "texture" && call) need(130, "texture()");
    if (t == "inverse" && call) need(140, "inverse()");
    if (t == "transpose" && call) need(120, "transpose()");
    if (t == "flat" || t == "smooth" || t == "noperspective") need(130, "interpolation qualifiers");
    if (t == "uint" || t == "uvec2" || t == "uvec3" || t == "uvec4") need(130, "unsigned integers");
    if (t == "double" || t.starts_with("dvec") || t.starts_with("dmat")) {
      need(400, "doubles");
      doubles = true;
    }
  }
  if (precision && !doubles) {
    v.es = true;
    v.reasons.insert(v.reasons.begin(), "precision statements");
  }
  return v;
}

}  // namespace shadepipe::detail
