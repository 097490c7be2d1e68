// Building a program (program_builder.hpp): the binary cache first, then compile, link and
// store, with every info log read the same way for built-in and custom programs.
#include "program/program_builder.hpp"

#include <utility>

namespace shadepipe::detail {

namespace {

/// The info log of a shader or program object, cut at its terminating NUL; "" when empty.
std::string info_log(const gl::Api& gl, GLuint object, bool program) {
  GLint len = 0;
  if (program)
    gl.GetProgramiv(object, GL_INFO_LOG_LENGTH, &len);
  else
    gl.GetShaderiv(object, GL_INFO_LOG_LENGTH, &len);
  if (len <= 1) return {};
  std::string log(static_cast<std::size_t>(len), '\0');
  if (program)
    gl.GetProgramInfoLog(object, len, nullptr, log.data());
  else
    gl.GetShaderInfoLog(object, len, nullptr, log.data());
  log.resize(std::char_traits<char>::length(log.c_str()));
  return log;
}

/// Compiles one stage; `ok` says whether it compiled, `log` holds what the driver said.
gl::Shader compile_shader(const gl::Api& gl, GLenum type, const std::string& source, bool& ok,
                          std::string& log) {
  gl::Shader shader(gl, gl.CreateShader(type));
  const char* text = source.c_str();
  const GLint length = static_cast<GLint>(source.size());
  gl.ShaderSource(shader.get(), 1, &text, &length);
  gl.CompileShader(shader.get());
  GLint status = GL_FALSE;
  gl.GetShaderiv(shader.get(), GL_COMPILE_STATUS, &status);
  log = info_log(gl, shader.get(), false);
  ok = status == GL_TRUE;
  return shader;
}

/// Compiles and links into `build`: its program when every step succeeds, else `failed`.
void compile_and_link(const gl::Api& gl, const ProgramBinaryCache& cache,
                      const ProgramSources& sources, ProgramBuild& build) {
  bool ok = false;
  gl::Shader vs = compile_shader(gl, GL_VERTEX_SHADER, sources.vertex, ok, build.logs.vertex);
  if (!ok) {
    build.failed = BuildStep::vertex;
    return;
  }
  gl::Shader fs = compile_shader(gl, GL_FRAGMENT_SHADER, sources.fragment, ok, build.logs.fragment);
  if (!ok) {
    build.failed = BuildStep::fragment;
    return;
  }
  gl::Program program = gl::Program::create(gl);
  const GLuint p = program.get();
  gl.AttachShader(p, vs.get());
  gl.AttachShader(p, fs.get());
  for (const AttributeBinding& a : sources.attributes) gl.BindAttribLocation(p, a.location, a.name);
  cache.prepare_for_link(p);
  gl.LinkProgram(p);
  GLint status = GL_FALSE;
  gl.GetProgramiv(p, GL_LINK_STATUS, &status);
  build.logs.link = info_log(gl, p, true);
  if (status != GL_TRUE) {
    build.failed = BuildStep::link;
    return;
  }
  gl.DetachShader(p, vs.get());
  gl.DetachShader(p, fs.get());
  build.program = std::move(program);
}

}  // namespace

Result<ProgramBuild> build_program(const gl::Api& gl, ProgramBinaryCache& cache,
                                   const ProgramSources& sources, CacheUse& use,
                                   const BuildNotes& notes) {
  ProgramBuild build;
  Sha256Digest key{};
  if (cache.enabled()) {
    key = cache.key(sources.key);
    std::string earlier;
    auto cached = cache.load(key, earlier);
    if (!earlier.empty())
      return make_error(ErrorCode::gl_error,
                        "GL errors were pending before a program was loaded: " + earlier);
    if (cached) {
      use.hit = true;
      build.program = std::move(cached->program);
      build.notes = std::move(cached->notes);
      return build;
    }
    use.miss = true;
  }
  compile_and_link(gl, cache, sources, build);
  if (build.failed) return build;
  const std::string kept = notes ? notes(build.logs) : std::string();
  if (cache.enabled()) use.warning = cache.store(key, build.program.get(), kept);
  return build;
}

}  // namespace shadepipe::detail
