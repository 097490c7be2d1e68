// Custom programs on GL (custom_program.hpp). Nothing is prepended to a caller's source: it
// is compiled as written, on a context of the profile it needs (the caller picks the
// context: required_profile), so every line number a driver reports is already a line of
// the caller's own file. The one edit: a #version newer than the driver's newest GLSL is
// lowered to that newest, in place on its own line (4.60 on a 4.50 driver), with a warning.
#include "program/custom_program.hpp"

#include <shadepipe/shader_diagnostics.hpp>

#include <algorithm>
#include <array>
#include <memory>
#include <set>

#include "program/glsl_syntax.hpp"
#include "program/name_distance.hpp"

namespace shadepipe::detail {

namespace {

std::string located(const ShaderDiagnostic& d) {
  std::string where;
  if (d.line > 0)
    where = "line " + std::to_string(d.line) +
            (d.column > 0 ? ":" + std::to_string(d.column) : "") + ": ";
  return where + d.message;
}

/// "a", "a and b", "a, b and c".
std::string listed(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += i + 1 == items.size() ? " and " : ", ";
    out += items[i];
  }
  return out;
}

/// What a failing stage without a #version line is told first: that the line is missing and
/// which version its syntax needs. "" for a source with the line.
std::string missing_version(const std::string& stage, const std::string& source) {
  if (source.empty() || glsl_version(source).explicit_directive) return {};
  const SyntaxVersion v = syntax_version(source, stage == "fragment");
  std::string hint = "it has no #version line, so it is compiled as GLSL 1.10";
  if (v.number == 110 && !v.es) return hint + ", and nothing in its syntax needs a newer one; ";
  return hint + ", but its syntax needs " + v.directive() + " or newer (" + listed(v.reasons) +
         "); ";
}

Error compile_failure(const std::string& stage, const std::string& log, std::string path,
                      const std::string& source = {}) {
  auto failure = std::make_shared<ShaderFailure>();
  failure->stage = stage;
  failure->log = log;
  failure->errors = parse_info_log(log);
  std::string first;
  for (const ShaderDiagnostic& d : failure->errors) {
    if (d.severity == "error") {
      first = located(d);
      break;
    }
  }
  if (first.empty() && !failure->errors.empty()) first = located(failure->errors.front());
  const std::string what =
      stage == "link" ? "the program does not link" : "the " + stage + " shader does not compile";
  const std::string hint = missing_version(stage, source);
  if (!hint.empty() && first.empty()) first = "the driver gives no message";
  Error e = make_error(ErrorCode::shader_compile, what + (first.empty() ? "" : ": " + hint + first),
                       std::move(path));
  e.shader = std::move(failure);
  return e;
}

void collect_warnings(const std::string& stage, const std::string& log,
                      std::vector<std::string>& out) {
  for (const ShaderDiagnostic& d : parse_info_log(log))
    if (d.severity == "warning") out.push_back(stage + ": " + located(d));
}

std::string version_text(int v) {
  return std::to_string(v / 100) + "." + (v % 100 < 10 ? "0" : "") + std::to_string(v % 100);
}

/// The source with its #version number lowered to `newest` when it asks for more.
std::string capped(const std::string& source, int newest, const std::string& stage,
                   std::vector<std::string>& warnings) {
  const GlslVersion v = glsl_version(source);
  if (newest <= 0 || !v.explicit_directive || v.es || v.number <= newest) return source;
  std::size_t line_start = 0;
  for (int line = 1; line < v.line && line_start != std::string::npos; ++line) {
    line_start = source.find('\n', line_start);
    if (line_start != std::string::npos) ++line_start;
  }
  if (line_start == std::string::npos) return source;
  const std::size_t keyword = source.find("version", line_start);
  const std::size_t digits = source.find_first_of("0123456789", keyword);
  const std::size_t end = source.find_first_not_of("0123456789", digits);
  if (keyword == std::string::npos || digits == std::string::npos) return source;
  std::string out = source;
  out.replace(digits, (end == std::string::npos ? out.size() : end) - digits,
              std::to_string(newest));
  warnings.push_back("the " + stage + " shader asks for GLSL " + version_text(v.number) +
                     "; this driver's newest is " + version_text(newest) +
                     ", so it is compiled as " + version_text(newest) +
                     " (its #version line is rewritten in place; line numbers are unchanged)");
  return out;
}

/// Reads a uniform element's current value as doubles.
std::vector<double> read_uniform(const gl::Api& gl, GLuint program, GLint location,
                                 const GlslType& t) {
  const std::size_t n = static_cast<std::size_t>(t.components());
  std::vector<double> out(n, 0.0);
  if (location < 0 || t.base == 'o') return out;
  switch (t.base) {
    case 'f': {
      GLfloat v[16] = {};
      gl.GetUniformfv(program, location, v);
      std::copy_n(v, n, out.begin());
      break;
    }
    case 'd':
      if (gl.GetUniformdv != nullptr) gl.GetUniformdv(program, location, out.data());
      break;
    case 'u': {
      GLuint v[4] = {};
      gl.GetUniformuiv(program, location, v);
      std::copy_n(v, n, out.begin());
      break;
    }
    default: {  // int, bool
      GLint v[4] = {};
      gl.GetUniformiv(program, location, v);
      std::copy_n(v, n, out.begin());
      break;
    }
  }
  return out;
}

/// Sets `count` elements starting at `location` from values in GLSL order.
void write_uniform(const gl::Api& gl, GLint location, const GlslType& t, GLsizei count,
                   const double* values) {
  const std::size_t n = static_cast<std::size_t>(t.components()) * static_cast<std::size_t>(count);
  if (location < 0 || n == 0) return;
  if (t.base == 'd') {
    using Vec = void (*)(GLint, GLsizei, const GLdouble*);
    using Mat = void (*)(GLint, GLsizei, GLboolean, const GLdouble*);
    Vec vec = nullptr;
    Mat mat = nullptr;
    if (!t.is_matrix()) {
      const Vec fns[] = {gl.Uniform1dv, gl.Uniform2dv, gl.Uniform3dv, gl.Uniform4dv};
      vec = fns[t.rows - 1];
    } else {
      const Mat fns[3][3] = {{gl.UniformMatrix2dv, gl.UniformMatrix2x3dv, gl.UniformMatrix2x4dv},
                             {gl.UniformMatrix3x2dv, gl.UniformMatrix3dv, gl.UniformMatrix3x4dv},
                             {gl.UniformMatrix4x2dv, gl.UniformMatrix4x3dv, gl.UniformMatrix4dv}};
      mat = fns[t.columns - 2][t.rows - 2];
    }
    if (vec != nullptr) vec(location, count, values);
    if (mat != nullptr) mat(location, count, GL_FALSE, values);
    return;
  }
  if (t.base == 'f') {
    std::vector<GLfloat> f(values, values + n);
    if (!t.is_matrix()) {
      const decltype(gl.Uniform1fv) fns[] = {gl.Uniform1fv, gl.Uniform2fv, gl.Uniform3fv,
                                             gl.Uniform4fv};
      fns[t.rows - 1](location, count, f.data());
    } else {
      const decltype(gl.UniformMatrix4fv) fns[3][3] = {
          {gl.UniformMatrix2fv, gl.UniformMatrix2x3fv, gl.UniformMatrix2x4fv},
          {gl.UniformMatrix3x2fv, gl.UniformMatrix3fv, gl.UniformMatrix3x4fv},
          {gl.UniformMatrix4x2fv, gl.UniformMatrix4x3fv, gl.UniformMatrix4fv}};
      fns[t.columns - 2][t.rows - 2](location, count, GL_FALSE, f.data());
    }
    return;
  }
  if (t.base == 'u') {
    std::vector<GLuint> u(n);
    for (std::size_t i = 0; i < n; ++i) u[i] = static_cast<GLuint>(values[i]);
    const decltype(gl.Uniform1uiv) fns[] = {gl.Uniform1uiv, gl.Uniform2uiv, gl.Uniform3uiv,
                                            gl.Uniform4uiv};
    fns[t.rows - 1](location, count, u.data());
    return;
  }
  std::vector<GLint> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = t.base == 'b' ? (values[i] != 0.0 ? 1 : 0) : static_cast<GLint>(values[i]);
  const decltype(gl.Uniform1iv) fns[] = {gl.Uniform1iv, gl.Uniform2iv, gl.Uniform3iv,
                                         gl.Uniform4iv};
  fns[t.rows - 1](location, count, v.data());
}

/// Sets elements [first, first + count) of a slot.
void set_elements(const gl::Api& gl, UniformSlot& slot, int first, int count, const double* values,
                  bool dirty) {
  const int per = slot.decl.type.components();
  for (int i = 0; i < count; ++i) {
    const std::size_t e = static_cast<std::size_t>(first + i);
    write_uniform(gl, slot.locations[e], slot.decl.type, 1, values + i * per);
    slot.dirty[e] = dirty;
  }
}

std::string display_name(const DeclaredUniform& u) {
  return u.name + (u.array ? "[" + std::to_string(u.size) + "]" : "");
}

std::string joined(const std::vector<std::string>& lines, std::size_t from) {
  std::string out;
  for (std::size_t i = from; i < lines.size(); ++i) {
    if (i > from) out += '\n';
    out += lines[i];
  }
  return out;
}

void append_lines(const std::string& text, std::vector<std::string>& out) {
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    out.push_back(text.substr(at, end - at));
    at = end + 1;
  }
}

constexpr std::array kSemantics{VertexSemantic::position, VertexSemantic::normal,
                                VertexSemantic::color, VertexSemantic::texcoord};
constexpr std::array kSemanticKeys{"position", "normal", "color", "texcoord"};
constexpr std::array kSemanticFeeds{
    "the mesh's object-space positions", "the mesh's object-space normals",
    "the mesh's vertex colours (glTF COLOR_0, an inline mesh's \"colors\")",
    "the mesh's texture coordinates (glTF TEXCOORD_0, an inline mesh's \"texcoords\")"};

/// The names a semantic may be fed through, in the order they are tried: the request's
/// alone, else the default and the presets' (less any the request gives another semantic).
std::vector<std::string> attribute_choices(const CustomShaders& s, VertexSemantic semantic) {
  if (auto it = s.attributes.find(semantic); it != s.attributes.end()) return {it->second};
  std::vector<std::string> out;
  for (const AttributeName& a : attribute_names(semantic)) {
    bool elsewhere = false;
    for (const auto& [other, name] : s.attributes) elsewhere = elsewhere || name == a.name;
    if (!elsewhere) out.emplace_back(a.name);
  }
  return out;
}

/// The name bound to each semantic's location before linking: the first choice the vertex
/// source declares as an input, else the first choice ("" when there is none).
std::array<std::string, 4> bound_attribute_names(const CustomShaders& s,
                                                 const std::string& vertex) {
  const std::vector<std::string> inputs = declared_vertex_inputs(vertex);
  std::array<std::string, 4> out;
  for (std::size_t k = 0; k < kSemantics.size(); ++k) {
    const std::vector<std::string> choices = attribute_choices(s, kSemantics[k]);
    if (choices.empty()) continue;
    out[k] = choices.front();
    for (const std::string& c : choices) {
      if (std::find(inputs.begin(), inputs.end(), c) != inputs.end()) {
        out[k] = c;
        break;
      }
    }
  }
  return out;
}

/// The semantic an attribute's name suggests (colour, texture coordinates, normal,
/// position: "col", "tex" or "uv", "norm" or "nrm", "pos" or "vert"), or -1.
int guessed_semantic(std::string_view name) {
  std::string n = folded_name(name);
  for (std::size_t at = n.find("vertex"); at != std::string::npos; at = n.find("vertex", at))
    n.replace(at, 6, "vert");  // "vertex" holds "tex" but says position
  const auto has = [&](const char* part) { return n.find(part) != std::string::npos; };
  if (has("col")) return 2;
  if (has("tex") || has("uv")) return 3;
  if (has("norm") || has("nrm")) return 1;
  if (has("pos") || has("vert")) return 0;
  return -1;
}

/// The warning for an active attribute no semantic is fed through.
std::string unfed_warning(const std::string& name, const std::array<std::string, 4>& fed,
                          const std::array<GLint, 4>& locations) {
  std::string w = "attribute \"" + name + "\" is not fed and reads a constant (0, 0, 0, 1); ";
  std::vector<std::string> known(fed.begin(), fed.end());
  for (VertexSemantic s : kSemantics)
    for (const AttributeName& a : attribute_names(s)) known.emplace_back(a.name);
  if (auto miss = nearest_miss(name, known)) w += "did you mean \"" + *miss + "\"? Or ";
  const int k = guessed_semantic(name);
  if (k < 0) {
    std::vector<std::string> feeds;
    const char* what[] = {"positions", "normals", "vertex colours", "texture coordinates"};
    for (std::size_t i = 0; i < fed.size(); ++i)
      feeds.push_back(std::string(what[i]) + " to \"" + fed[i] + "\"");
    return w + "shadepipe feeds " + listed(feeds) + "; \"attributes\" renames them";
  }
  const std::size_t i = static_cast<std::size_t>(k);
  w += "\"attributes\": {\"" + std::string(kSemanticKeys[i]) + "\": \"" + name + "\"} feeds it " +
       kSemanticFeeds[i];
  if (locations[i] >= 0) w += " (now fed to \"" + fed[i] + "\")";
  return w;
}

/// "the lecture's interface" and the like, for the interface a uniform name belongs to.
std::string interface_label(std::string_view name) {
  bool shared = false;
  const auto owner = uniform_interface(name, &shared);
  if (shared) return "the lecture's and the modern interface";
  switch (owner.value_or(Interface::modern)) {
    case Interface::lecture:
      return "the lecture's interface";
    case Interface::modern:
      return "the modern interface";
    case Interface::angel:
      return "Angel's interface";
    case Interface::learnopengl:
      return "LearnOpenGL's interface";
  }
  return {};
}

/// The warning for a declared uniform nothing set: why, when a preset leaves it out on
/// purpose; the interface name it is a near miss of, when it is one.
std::string unset_warning(const DeclaredUniform& u) {
  const std::string head =
      "uniform \"" + display_name(u) + "\" (" + std::string(u.type.name) + ") is ";
  if (const std::string_view why = preset_unbound_reason(u.name); !why.empty())
    return head + "not bound: " + std::string(why) +
           "; it keeps its initial value unless \"uniforms\" gives it";
  std::string w = head + "declared but nothing sets it: it keeps its initial value; ";
  const std::string plain = without_indices(u.name);
  const auto miss = u.type.base == 'o' || uniform_interface(u.name)
                        ? std::nullopt
                        : nearest_miss(plain, interface_uniform_names());
  if (!miss) return w + "give it in \"uniforms\" or use a name of the documented interface";
  const std::string suggestion = with_indices(*miss, u.name);
  return w + "did you mean \"" + suggestion + "\" (" + interface_label(suggestion) +
         ")? Names are bound only as written";
}

}  // namespace

Result<CustomProgram> build_custom_program(const gl::Api& gl, const CustomShaders& shaders,
                                           int newest_glsl, ProgramBinaryCache& cache,
                                           CacheUse& use) {
  CustomProgram out;
  const std::string vertex = capped(shaders.vertex, newest_glsl, "vertex", out.warnings);
  const std::string fragment = capped(shaders.fragment, newest_glsl, "fragment", out.warnings);
  const std::array<std::string, 4> bound = bound_attribute_names(shaders, vertex);
  // Warnings from here on are the driver's: what a cached binary has to say again.
  const std::size_t first_driver_warning = out.warnings.size();
  const std::string_view key[] = {"custom", vertex,   fragment, bound[0],
                                  bound[1], bound[2], bound[3]};
  std::vector<AttributeBinding> attributes;
  for (std::size_t k = 0; k < bound.size(); ++k)
    if (!bound[k].empty()) attributes.push_back({static_cast<GLuint>(k), bound[k].c_str()});
  // Linked from source: the driver's warnings, which are also what a cache hit reports.
  const BuildNotes driver_warnings = [&](const BuildLogs& logs) {
    collect_warnings("vertex shader", logs.vertex, out.warnings);
    collect_warnings("fragment shader", logs.fragment, out.warnings);
    collect_warnings("link", logs.link, out.warnings);
    return joined(out.warnings, first_driver_warning);
  };
  auto built = build_program(gl, cache, {key, vertex, fragment, attributes}, use, driver_warnings);
  if (!built) return built.error();
  if (built->failed) {
    switch (*built->failed) {
      case BuildStep::vertex:
        return compile_failure("vertex", built->logs.vertex, shaders.path + "/vertex", vertex);
      case BuildStep::fragment:
        return compile_failure("fragment", built->logs.fragment, shaders.path + "/fragment",
                               fragment);
      case BuildStep::link:
        return compile_failure("link", built->logs.link, shaders.path);
    }
  }
  out.program = std::move(built->program);
  if (use.hit) append_lines(built->notes, out.warnings);
  const GLuint p = out.program.get();

  // Attributes: the four semantics the renderer feeds, and a warning for any other.
  std::array<std::string, 4> fed = bound;
  std::array<GLint, 4> locations{-1, -1, -1, -1};
  std::vector<Interface> attribute_interfaces;
  for (std::size_t k = 0; k < kSemantics.size(); ++k) {
    for (const std::string& c : attribute_choices(shaders, kSemantics[k])) {
      locations[k] = gl.GetAttribLocation(p, c.c_str());
      if (locations[k] < 0) continue;
      fed[k] = c;
      for (const AttributeName& a : attribute_names(kSemantics[k]))
        if (a.name == c && a.preset) attribute_interfaces.push_back(*a.preset);
      break;
    }
  }
  out.position = locations[0];
  out.normal = locations[1];
  out.color = locations[2];
  out.texcoord = locations[3];
  GLint count = 0, max_length = 0;
  gl.GetProgramiv(p, GL_ACTIVE_ATTRIBUTES, &count);
  gl.GetProgramiv(p, GL_ACTIVE_ATTRIBUTE_MAX_LENGTH, &max_length);
  std::vector<char> name(static_cast<std::size_t>(std::max(max_length, 1)) + 1);
  std::vector<std::string> active;
  for (GLint i = 0; i < count; ++i) {
    GLint size = 0;
    GLenum type = 0;
    gl.GetActiveAttrib(p, static_cast<GLuint>(i), static_cast<GLsizei>(name.size()), nullptr, &size,
                       &type, name.data());
    const std::string n = name.data();
    if (n.starts_with("gl_")) continue;
    active.push_back(n);
    bool is_fed = false;
    for (std::size_t k = 0; k < fed.size(); ++k)
      is_fed = is_fed || (locations[k] >= 0 && n == fed[k]);
    if (!is_fed) out.warnings.push_back(unfed_warning(n, fed, locations));
  }
  if (out.position < 0) {
    std::string w = "the program declares no position attribute \"" + fed[0] + "\"";
    if (!shaders.attributes.contains(VertexSemantic::position))
      w += " (nor Angel's \"vPosition\" or LearnOpenGL's \"aPos\")";
    w += ": no vertex positions reach it";
    if (auto miss = nearest_miss(fed[0], active)) w += "; did you mean \"" + *miss + "\"?";
    out.warnings.push_back(std::move(w));
  }

  // Uniforms: every active one outside a block.
  gl.GetProgramiv(p, GL_ACTIVE_UNIFORMS, &count);
  gl.GetProgramiv(p, GL_ACTIVE_UNIFORM_MAX_LENGTH, &max_length);
  name.assign(static_cast<std::size_t>(std::max(max_length, 1)) + 1, '\0');
  std::vector<DeclaredUniform> declared;
  std::set<std::string> blocks_warned;
  for (GLint i = 0; i < count; ++i) {
    GLint size = 0;
    GLenum type = 0;
    const GLuint index = static_cast<GLuint>(i);
    gl.GetActiveUniform(p, index, static_cast<GLsizei>(name.size()), nullptr, &size, &type,
                        name.data());
    std::string n = name.data();
    GLint block = -1;
    gl.GetActiveUniformsiv(p, 1, &index, GL_UNIFORM_BLOCK_INDEX, &block);
    if (block >= 0) {
      if (blocks_warned.insert(n).second)
        out.warnings.push_back("uniform \"" + n +
                               "\" is in a uniform block; shadepipe does not bind blocks");
      continue;
    }
    if (n.starts_with("gl_")) {
      out.warnings.push_back("built-in uniform \"" + n +
                             "\" (fixed-function state) is not set by shadepipe; use the "
                             "documented interface (api/SHADERS.md)");
      continue;
    }
    if (const auto sampler = sampler_type(type)) {
      add_sampler(gl, p, n, size, *sampler, out.samplers);
      continue;
    }
    UniformSlot slot;
    slot.decl.type = glsl_type(type);
    slot.decl.size = std::max(size, 1);
    if (n.ends_with("[0]")) {
      n.resize(n.size() - 3);
      slot.decl.array = true;
    }
    slot.decl.name = n;
    for (int e = 0; e < slot.decl.size; ++e) {
      const std::string element = slot.decl.array ? n + "[" + std::to_string(e) + "]" : n;
      const GLint location = gl.GetUniformLocation(p, element.c_str());
      slot.locations.push_back(location);
      slot.initial.push_back(read_uniform(gl, p, location, slot.decl.type));
    }
    slot.dirty.assign(slot.locations.size(), false);
    declared.push_back(slot.decl);
    out.uniforms.push_back(std::move(slot));
  }
  out.light_capacity = light_capacity(declared);
  out.typed_lights = typed_light_room(declared);
  out.light_products = angel_light_products(vertex, fragment);
  out.interfaces = detect_interfaces(declared, attribute_interfaces);
  if (std::string e = gl::drain_errors(gl); !e.empty())
    return make_error(ErrorCode::gl_error, "introspecting the program raised " + e, shaders.path);
  return out;
}

Status bind_custom_uniforms(const gl::Api& gl, CustomProgram& program, const CustomShaders& shaders,
                            const DrawInputs& draw, std::vector<std::string>& warnings) {
  const auto request_path = [&](const std::string& name) {
    return shaders.path + "/uniforms/" + pointer_token(name);
  };
  std::set<std::string> used;
  for (UniformSlot& slot : program.uniforms) {
    const DeclaredUniform& u = slot.decl;
    std::vector<bool> set(slot.locations.size(), false);
    // The request's value for the whole uniform (or array).
    if (auto it = shaders.uniforms.find(u.name); it != shaders.uniforms.end()) {
      used.insert(it->first);
      int elements = 0;
      if (std::string why = check_uniform_value(it->second, u, false, elements); !why.empty())
        return make_error(ErrorCode::invalid_request, "uniform \"" + u.name + "\" " + why,
                          request_path(it->first));
      set_elements(gl, slot, 0, elements, it->second.values.data(), true);
      std::fill_n(set.begin(), elements, true);
      const std::size_t given =
          it->second.values.size() / static_cast<std::size_t>(u.type.components());
      if (given > static_cast<std::size_t>(elements))
        warnings.push_back("uniform \"" + u.name + "\": the request gives " +
                           std::to_string(given) + " elements, but only " +
                           std::to_string(elements) + " are active; the rest are left out");
    }
    // The request's values for single elements.
    if (u.array) {
      for (int e = 0; e < u.size; ++e) {
        const std::string element = u.name + "[" + std::to_string(e) + "]";
        auto it = shaders.uniforms.find(element);
        if (it == shaders.uniforms.end()) continue;
        used.insert(it->first);
        int elements = 0;
        if (std::string why = check_uniform_value(it->second, u, true, elements); !why.empty())
          return make_error(ErrorCode::invalid_request, "uniform \"" + element + "\" " + why,
                            request_path(it->first));
        set_elements(gl, slot, e, 1, it->second.values.data(), true);
        set[static_cast<std::size_t>(e)] = true;
      }
    }
    if (std::find(set.begin(), set.end(), false) == set.end()) continue;
    // The documented interface.
    std::string problem;
    if (auto v = interface_value(u, draw, program.light_capacity, problem)) {
      const int per = u.type.components();
      for (int e = 0; e < v->elements && e < u.size; ++e)
        if (!set[static_cast<std::size_t>(e)])
          set_elements(gl, slot, e, 1, v->values.data() + e * per, false);
      continue;
    }
    if (!problem.empty())
      warnings.push_back(problem);
    else if (std::find(set.begin(), set.end(), true) == set.end())
      warnings.push_back(unset_warning(u));
    // Whatever is still unset goes back to its initial value.
    for (std::size_t e = 0; e < set.size(); ++e) {
      if (set[e] || !slot.dirty[e]) continue;
      write_uniform(gl, slot.locations[e], u.type, 1, slot.initial[e].data());
      slot.dirty[e] = false;
    }
  }
  std::vector<std::string> declared;  // the candidates of near misses, when there are any
  for (const auto& [name, value] : shaders.uniforms) {
    if (used.contains(name)) continue;
    if (declared.empty())
      for (const UniformSlot& slot : program.uniforms) declared.push_back(slot.decl.name);
    std::string w = "uniform \"" + name +
                    "\" in the request is not an active uniform of the program (not declared, or "
                    "unused and optimised away); it is ignored";
    if (auto miss = nearest_miss(name, declared)) w += "; did you mean \"" + *miss + "\"?";
    warnings.push_back(std::move(w));
  }
  for (const LightProduct& product : program.light_products)
    if (!shaders.uniforms.contains(product.uniform)) warnings.push_back(product.warning);
  if (std::string w = lights_left_out(program.light_capacity, program.typed_lights, *draw.frame);
      !w.empty())
    warnings.push_back(std::move(w));
  return Ok{};
}

}  // namespace shadepipe::detail
