// What a GLSL source's text says before any driver sees it: the vertex inputs it declares
// (so that the attribute names of an interface preset can be bound to their locations
// before linking), the GLSL version its syntax needs (for the compile failure of a source
// whose #version line is missing) and the products of two names it forms (for a hint on
// Angel's light position). A small hand-written scanner: comments and preprocessor lines
// are skipped, declarations at global scope are read by their qualifiers. It guides binding
// and hints only; what the program declares is asked of the linked program.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace shadepipe::detail {

/// The names a vertex source declares as inputs at global scope (`in` or `attribute`
/// variables, `layout(...)` ones included), in source order.
std::vector<std::string> declared_vertex_inputs(std::string_view source);

/// Whether the source multiplies `left` by `right` directly: the tokens `left * right`, in
/// any spacing and parentheses around the product ("(ModelView*LightPosition).xyz").
bool multiplies(std::string_view source, std::string_view left, std::string_view right);

/// The oldest GLSL version whose syntax a source uses, as far as the scanner can tell.
struct SyntaxVersion {
  int number = 110;  ///< 110 when nothing newer shows
  bool es = false;   ///< precision statements: OpenGL ES GLSL (100 or 300 es)
  /// What shows it, e.g. "layout qualifiers", in source order of first use, each once.
  std::vector<std::string> reasons;
  /// "#version 330", "#version 300 es", "#version 100".
  std::string directive() const;
};

/// Reads the syntax of a vertex (`fragment` false) or fragment source: global `in`/`out`
/// variables, interpolation qualifiers, `texture()`, unsigned types (1.30), `inverse()`
/// and uniform blocks (1.40), `layout(` (3.30), doubles (4.00), `transpose()` (1.20), and
/// `precision` statements (ES; 300 es with any of the 1.30+ features, else 100).
SyntaxVersion syntax_version(std::string_view source, bool fragment);

}  // namespace shadepipe::detail
