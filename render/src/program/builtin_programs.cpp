// The built-in programs (builtin_programs.hpp). Every variant shares one set of sources:
// lighting.glsl, then builtin_vertex.glsl or builtin_fragment.glsl, after the #version line
// (GLSL 4.00 for the exact sphere's per-sample ray cast, else 3.30) and the key's preamble;
// #line directives number each file from 1 (source 1: lighting.glsl, 2: the stage's own).
#include "program/builtin_programs.hpp"

#include <algorithm>
#include <cstdlib>
#include <utility>

#include "program/program_builder.hpp"
#include "program/shader_sources.hpp"
#include "stopwatch.hpp"

namespace shadepipe::detail {

namespace {

/// Programs with compiled-in lighting are keyed by their values; a service with changing
/// lights makes many. Past this bound they are dropped (the uniform variants stay).
constexpr std::size_t kMaxInlinedPrograms = 64;

/// A link failure quotes at most this much of the driver's log.
constexpr std::size_t kMaxLinkLog = 2047;

Error build_failure(const FeatureKey& key, const ProgramBuild& built) {
  if (*built.failed == BuildStep::link)
    return make_error(ErrorCode::shader_compile,
                      "built-in program " + key.name() +
                          " failed to link: " + built.logs.link.substr(0, kMaxLinkLog));
  const bool vertex = *built.failed == BuildStep::vertex;
  return make_error(
      ErrorCode::shader_compile,
      std::string("built-in ") + (vertex ? "vertex" : "fragment") +
          " shader failed to compile: " + (vertex ? built.logs.vertex : built.logs.fragment));
}

}  // namespace

GLint BuiltinProgram::location(const std::string& name) {
  if (auto it = locations_.find(name); it != locations_.end()) return it->second;
  const GLint loc = gl_->GetUniformLocation(program_.get(), name.c_str());
  locations_.emplace(name, loc);
  return loc;
}

void BuiltinProgram::set_vec3(const std::string& name, const glm::dvec3& v) {
  const GLfloat f[3] = {static_cast<GLfloat>(v.x), static_cast<GLfloat>(v.y),
                        static_cast<GLfloat>(v.z)};
  gl_->Uniform3fv(location(name), 1, f);
}

void BuiltinProgram::set_float(const std::string& name, double v) {
  gl_->Uniform1f(location(name), static_cast<GLfloat>(v));
}

void BuiltinProgram::set_transforms(const glm::dmat4& model_view, const glm::dmat4& projection,
                                    const glm::dmat3& normal_matrix) {
  GLfloat m4[16];
  for (int i = 0; i < 16; ++i) m4[i] = static_cast<GLfloat>(model_view[i / 4][i % 4]);
  gl_->UniformMatrix4fv(location("uModelView"), 1, GL_FALSE, m4);
  for (int i = 0; i < 16; ++i) m4[i] = static_cast<GLfloat>(projection[i / 4][i % 4]);
  gl_->UniformMatrix4fv(location("uProjection"), 1, GL_FALSE, m4);
  GLfloat m3[9];
  for (int i = 0; i < 9; ++i) m3[i] = static_cast<GLfloat>(normal_matrix[i / 3][i % 3]);
  gl_->UniformMatrix3fv(location("uNormalMatrix"), 1, GL_FALSE, m3);
}

void BuiltinProgram::set_material(const Material& mat) {
  set_vec3("uMaterial.ambient", mat.ambient);
  const GLfloat diffuse[4] = {
      static_cast<GLfloat>(mat.diffuse.r), static_cast<GLfloat>(mat.diffuse.g),
      static_cast<GLfloat>(mat.diffuse.b), static_cast<GLfloat>(mat.diffuse.a)};
  gl_->Uniform4fv(location("uMaterial.diffuse"), 1, diffuse);
  set_vec3("uMaterial.specular", mat.specular);
  set_float("uMaterial.shininess", mat.shininess);
  set_vec3("uMaterial.emission", mat.emission);
}

void BuiltinProgram::set_lights(const Frame& frame, const glm::dvec3& global_ambient) {
  set_vec3("uGlobalAmbient", global_ambient);
  int np = 0, nd = 0, ns = 0;
  for (const EyeLight& l : frame.lights) {
    std::string base;
    switch (l.kind) {
      case LightKind::point:
        base = "uPoint[" + std::to_string(np++) + "].";
        set_vec3(base + "position", l.position);
        set_vec3(base + "attenuation", l.attenuation);
        break;
      case LightKind::parallel:
        base = "uParallel[" + std::to_string(nd++) + "].";
        set_vec3(base + "direction", l.direction);
        break;
      case LightKind::spot:
        base = "uSpot[" + std::to_string(ns++) + "].";
        set_vec3(base + "position", l.position);
        set_vec3(base + "axis", l.direction);
        set_float(base + "cos_cutoff", l.cos_cutoff);
        set_float(base + "exponent", l.exponent);
        set_vec3(base + "attenuation", l.attenuation);
        break;
    }
    set_vec3(base + "ambient", l.ambient);
    set_vec3(base + "diffuse", l.diffuse);
    set_vec3(base + "specular", l.specular);
  }
}

void BuiltinProgram::set_exact_sphere(const glm::dmat4& model_view, double radius,
                                      bool orthographic) {
  const glm::dmat4 inv = glm::inverse(model_view);
  GLfloat m4[16];
  for (int i = 0; i < 16; ++i) m4[i] = static_cast<GLfloat>(inv[i / 4][i % 4]);
  gl_->UniformMatrix4fv(location("uInvModelView"), 1, GL_FALSE, m4);
  set_float("uSphereRadius", radius);
  gl_->Uniform1i(location("uOrthographic"), orthographic ? 1 : 0);
}

void BuiltinProgram::set_texture_transform(const glm::dmat3& transform) {
  GLfloat m3[9];
  for (int i = 0; i < 9; ++i) m3[i] = static_cast<GLfloat>(transform[i / 3][i % 3]);
  gl_->UniformMatrix3fv(location("uTexTransform"), 1, GL_FALSE, m3);
}

void BuiltinProgram::set_exposure(double exposure) {
  set_float("uExposure", exposure);
}

BuiltinPrograms::BuiltinPrograms(const gl::Api& gl, ProgramBinaryCache& cache)
    : gl_(gl), cache_(cache) {
  if (const char* dir = std::getenv("SHADEPIPE_SHADER_DIR")) shader_dir_ = dir;
}

Result<BuiltinProgram*> BuiltinPrograms::get(const FeatureKey& key, RenderStats& stats,
                                             std::vector<std::string>& warnings) {
  if (auto it = programs_.find(key); it != programs_.end()) {
    ++stats.shader_hits;
    return &it->second;
  }
  ++stats.shader_misses;
  const Stopwatch t0;
  auto lighting = shader_source("lighting.glsl", shader_dir_);
  auto vert = shader_source("builtin_vertex.glsl", shader_dir_);
  auto frag = shader_source("builtin_fragment.glsl", shader_dir_);
  for (auto* r : {&lighting, &vert, &frag})
    if (!*r) return r->error();
  const std::string head =
      std::string(key.exact_sphere ? "#version 400 core\n" : "#version 330 core\n") +
      key.preamble() + "#line 1 1\n" + lighting.value() + "\n#line 1 2\n";
  const std::string vertex_source = head + vert.value();
  const std::string fragment_source = head + frag.value();
  const std::string_view cache_key[] = {"built-in", vertex_source, fragment_source};
  CacheUse use;
  auto built = build_program(gl_, cache_, {cache_key, vertex_source, fragment_source, {}}, use);
  if (!built) return built.error();
  stats.shader_cache_hits += use.hit ? 1 : 0;
  stats.shader_cache_misses += use.miss ? 1 : 0;
  if (built->failed) return build_failure(key, *built);
  if (!use.warning.empty()) warnings.push_back(std::move(use.warning));
  stats.compile_ms += t0.ms();
  return &insert(key, BuiltinProgram(gl_, std::move(built->program)));
}

BuiltinProgram& BuiltinPrograms::insert(const FeatureKey& key, BuiltinProgram program) {
  if (!key.constants.empty()) {
    if (inlined_ >= kMaxInlinedPrograms) {
      std::erase_if(programs_, [](const auto& kv) { return !kv.first.constants.empty(); });
      inlined_ = 0;
      evicted_ = true;
    }
    ++inlined_;
  }
  return programs_.emplace(key, std::move(program)).first->second;
}

}  // namespace shadepipe::detail
