// Custom programs on GL (custom_program.hpp). Nothing is prepended to a caller's source: it
// is compiled as written, on a context of the profile it needs (the caller picks the
// context: required_profile), so every line number a driver reports is already a line of
// the caller's own file. The one edit: a #version newer than the driver's newest GLSL is
// lowered to that newest, in place on its own line (4.60 on a 4.50 driver), with a warning.
#include "program/custom_program.hpp"

#include <shadepipe/shader_diagnostics.hpp>

#include <algorithm>
#include <memory>
#include <set>

namespace shadepipe::detail {

namespace {

std::string located(const ShaderDiagnostic& d) {
  std::string where;
  if (d.line > 0)
    where = "line " + std::to_string(d.line) +
            (d.column > 0 ? ":" + std::to_string(d.column) : "") + ": ";
  return where + d.message;
}

Error compile_failure(const std::string& stage, const std::string& log, std::string path) {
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
  Error e = make_error(ErrorCode::shader_compile, what + (first.empty() ? "" : ": " + first),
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

}  // namespace

Result<CustomProgram> build_custom_program(const gl::Api& gl, const CustomShaders& shaders,
                                           int newest_glsl, ProgramBinaryCache& cache,
                                           CacheUse& use) {
  CustomProgram out;
  const std::string vertex = capped(shaders.vertex, newest_glsl, "vertex", out.warnings);
  const std::string fragment = capped(shaders.fragment, newest_glsl, "fragment", out.warnings);
  const std::string position_name = shaders.attribute(VertexSemantic::position);
  const std::string normal_name = shaders.attribute(VertexSemantic::normal);
  // Warnings from here on are the driver's: what a cached binary has to say again.
  const std::size_t first_driver_warning = out.warnings.size();
  const std::string_view key[] = {"custom", vertex, fragment, position_name, normal_name};
  const AttributeBinding attributes[] = {{0, position_name.c_str()}, {1, normal_name.c_str()}};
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
        return compile_failure("vertex", built->logs.vertex, shaders.path + "/vertex");
      case BuildStep::fragment:
        return compile_failure("fragment", built->logs.fragment, shaders.path + "/fragment");
      case BuildStep::link:
        return compile_failure("link", built->logs.link, shaders.path);
    }
  }
  out.program = std::move(built->program);
  if (use.hit) append_lines(built->notes, out.warnings);
  const GLuint p = out.program.get();

  // Attributes: the two the renderer feeds, and a warning for any other.
  GLint count = 0, max_length = 0;
  gl.GetProgramiv(p, GL_ACTIVE_ATTRIBUTES, &count);
  gl.GetProgramiv(p, GL_ACTIVE_ATTRIBUTE_MAX_LENGTH, &max_length);
  std::vector<char> name(static_cast<std::size_t>(std::max(max_length, 1)) + 1);
  for (GLint i = 0; i < count; ++i) {
    GLint size = 0;
    GLenum type = 0;
    gl.GetActiveAttrib(p, static_cast<GLuint>(i), static_cast<GLsizei>(name.size()), nullptr, &size,
                       &type, name.data());
    const std::string n = name.data();
    if (n.starts_with("gl_") || n == position_name || n == normal_name) continue;
    out.warnings.push_back("attribute \"" + n +
                           "\" is not fed and reads a constant (0, 0, 0, 1); shadepipe feeds "
                           "\"" +
                           position_name + "\" (position) and \"" + normal_name +
                           "\" (normal): rename them with \"attributes\", e.g. {\"position\": \"" +
                           n + "\"}");
  }
  out.position = gl.GetAttribLocation(p, position_name.c_str());
  out.normal = gl.GetAttribLocation(p, normal_name.c_str());
  if (out.position < 0)
    out.warnings.push_back("the program declares no position attribute \"" + position_name +
                           "\": no vertex positions reach it");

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
      warnings.push_back("uniform \"" + display_name(u) + "\" (" + std::string(u.type.name) +
                         ") is declared but nothing sets it: it keeps its initial value; give "
                         "it in \"uniforms\" or use a name of the documented interface");
    // Whatever is still unset goes back to its initial value.
    for (std::size_t e = 0; e < set.size(); ++e) {
      if (set[e] || !slot.dirty[e]) continue;
      write_uniform(gl, slot.locations[e], u.type, 1, slot.initial[e].data());
      slot.dirty[e] = false;
    }
  }
  for (const auto& [name, value] : shaders.uniforms)
    if (!used.contains(name))
      warnings.push_back("uniform \"" + name +
                         "\" in the request is not an active uniform of the program (not "
                         "declared, or unused and optimised away); it is ignored");
  if (program.light_capacity > 0 &&
      draw.scene->lights.size() > static_cast<std::size_t>(program.light_capacity)) {
    warnings.push_back("the program takes " + std::to_string(program.light_capacity) +
                       (program.light_capacity == 1 ? " light" : " lights") +
                       " but the scene has " + std::to_string(draw.scene->lights.size()) +
                       "; the rest are left out");
  }
  return Ok{};
}

}  // namespace shadepipe::detail
