// The GL renderer. One render: prepare the frame in double on the CPU (frame.hpp), make sure
// the framebuffer, the shader variants and the meshes exist (each cached), reset GL state in
// one place, draw opaque objects and then blended ones back to front, resolve, read back and
// check for GL errors. Caches live in Renderer::Impl, never in globals.
#include <shadepipe/renderer.hpp>

#include <shadepipe/mesh.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <unordered_map>
#include <utility>

#include "context/context_impl.hpp"
#include "gl/gl_api.hpp"
#include "gl/handles.hpp"
#include "program/custom_program.hpp"
#include "program/program_cache.hpp"
#include "program/shader_sources.hpp"
#include "program/shader_variant.hpp"
#include "renderer/frame.hpp"
#include "renderer/hidden_faces.hpp"
#include "renderer/inline_lighting.hpp"

namespace shadepipe {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct ProgramEntry {
  gl::Program program;
  std::unordered_map<std::string, GLint> locations;
};

/// How a mesh's vertices are laid out for the programs that draw it.
enum class MeshLayout {
  smooth,  ///< position, normal (vec3 each) at locations 0, 1
  flat,    ///< de-indexed: position, face normal, centroid at 0, 1, 2
  custom,  ///< position (w = 1), normal (w = 0) as vec4s, at the locations a custom program uses
};

struct GpuMesh {
  gl::VertexArray vao;
  gl::Buffer vertices;
  gl::Buffer indices;
  GLsizei count = 0;
  std::uint64_t triangles = 0;
  GLint fed_position = -1, fed_normal = -1;  ///< custom layout: the locations enabled now
  /// A closed primitive drawn with the built-in layouts while culling is on: its surface for
  /// finding hidden back faces (hidden_faces.hpp), and the visible triangles of the last view
  /// it was drawn in, kept for the next frame with the same view.
  std::optional<detail::CullMesh> closed;
  gl::Buffer visible_indices;
  GLsizei visible_count = 0;  ///< indices in visible_indices; -1: that view allows no culling
  /// model_view, projection, width, height of that view, as the GPU gets them.
  std::optional<std::array<float, 34>> visible_view;
};

struct Target {
  int width = 0, height = 0, samples = 0;
  bool is_float = false;
  /// The multisampled buffer holds floats while the image is 8-bit (float_samples below).
  bool float_samples = false;
  gl::Framebuffer draw_fbo;  // multisampled when samples > 1
  gl::Renderbuffer draw_color, draw_depth;
  gl::Framebuffer resolve_fbo;  // only when samples > 1
  gl::Renderbuffer resolve_color;
};

/// GL_PACK_INVERT_MESA (GL_MESA_pack_invert, in glext.h rather than glcorearb.h).
constexpr GLenum kPackInvertMesa = 0x8758;

constexpr std::size_t kMaxCachedMeshes = 256;
/// Programs with compiled-in lighting are keyed by their values; a service with changing
/// lights makes many. Past this bound they are dropped (the uniform variants stay).
constexpr std::size_t kMaxInlinedPrograms = 64;
/// InlineLighting::automatic: the least width x height x lights of a per-fragment draw
/// whose lighting is compiled in, per program the frame needs that way ...
constexpr std::uint64_t kInlineWork = std::uint64_t{1} << 21;
/// ... and the most such programs in one frame (each costs a compile; a frame of many
/// materials keeps uniforms however large it is).
constexpr std::size_t kMaxAutoInlinedPrograms = 8;
/// Custom programs are keyed by their whole sources; a grader sends many different ones.
constexpr std::size_t kMaxCachedCustomPrograms = 64;

/// The cache key of a custom program: everything that changes what is compiled or linked.
std::string custom_key(const CustomShaders& s) {
  std::string key = s.vertex;
  key += '\0';
  key += s.fragment;
  key += '\0';
  key += s.attribute(VertexSemantic::position);
  key += '\0';
  key += s.attribute(VertexSemantic::normal);
  return key;
}

}  // namespace

struct Renderer::Impl {
  Context* context;
  const gl::Api& gl;
  std::string shader_dir;
  std::map<detail::FeatureKey, ProgramEntry> programs;
  std::size_t inlined_programs = 0;  ///< of `programs`, those with compiled-in lighting
  InlineLighting inline_lighting;
  HiddenFaces cull_hidden;
  /// The light constants of the frame in progress when its draws compile their lighting
  /// in (plan_inlining), else nullopt.
  std::optional<std::string> inlined_lights;
  std::map<std::string, detail::CustomProgram> custom_programs;
  std::map<std::pair<std::uint64_t, MeshLayout>, GpuMesh> meshes;
  Target target;
  GLuint current_program = 0;
  std::vector<std::string> warnings;  ///< of the render in progress
  detail::ProgramBinaryCache binary_cache;

  int newest_glsl = 0;  ///< the context's GLSL version, e.g. 450
  /// GL_MESA_pack_invert: glReadPixels can deliver rows top-down, straight into the Image.
  bool pack_invert = false;
  /// Bottom-up rows when the driver cannot invert; kept, since fresh memory costs a page
  /// fault per 4 KiB on first touch (tens of microseconds each on some virtual machines).
  std::vector<std::uint8_t> readback;

  Impl(Context& c, const RendererOptions& options)
      : context(&c),
        gl(c.impl().gl),
        inline_lighting(options.inline_lighting),
        cull_hidden(options.cull_hidden),
        binary_cache(c.impl().gl, options.shader_cache_dir, options.shader_cache_max_bytes) {
    if (const char* dir = std::getenv("SHADEPIPE_SHADER_DIR")) shader_dir = dir;
    // "4.50", "4.50 (Compatibility Profile) Mesa ...": the leading major.minor.
    const std::string v = c.glsl_version();
    if (v.size() >= 4 && std::isdigit(static_cast<unsigned char>(v[0])) && v[1] == '.')
      newest_glsl = (v[0] - '0') * 100 + std::atoi(v.c_str() + 2);
    GLint extensions = 0;
    gl.GetIntegerv(GL_NUM_EXTENSIONS, &extensions);
    for (GLint i = 0; i < extensions && !pack_invert; ++i) {
      const GLubyte* name = gl.GetStringi(GL_EXTENSIONS, static_cast<GLuint>(i));
      pack_invert = name != nullptr &&
                    std::strcmp(reinterpret_cast<const char*>(name), "GL_MESA_pack_invert") == 0;
    }
  }

  Error gl_failure(const std::string& what) { return make_error(ErrorCode::gl_error, what); }

  /// The framebuffer of a w x h image with `samples` samples (0 or 1: none). `is_float`:
  /// float colour throughout (RenderOptions::float_output). `float_samples`: float samples
  /// resolved into an 8-bit image, so that per-sample colours are rounded to 8 bits once,
  /// after the resolve averages them, rather than once per sample and again after it.
  Status ensure_target(int w, int h, int samples, bool is_float, bool float_samples) {
    float_samples = float_samples && samples > 1 && !is_float;
    if (target.draw_fbo && target.width == w && target.height == h && target.samples == samples &&
        target.is_float == is_float && target.float_samples == float_samples)
      return Ok{};
    target = Target{};
    const GLenum color_format = is_float || float_samples ? GL_RGBA32F : GL_RGBA8;
    const GLsizei s = samples > 1 ? samples : 0;
    auto storage = [&](gl::Renderbuffer& rb, GLenum format, GLsizei n) {
      rb = gl::Renderbuffer::create(gl);
      gl.BindRenderbuffer(GL_RENDERBUFFER, rb.get());
      gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, n, format, w, h);
    };
    target.draw_fbo = gl::Framebuffer::create(gl);
    gl.BindFramebuffer(GL_FRAMEBUFFER, target.draw_fbo.get());
    storage(target.draw_color, color_format, s);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                               target.draw_color.get());
    storage(target.draw_depth, GL_DEPTH_COMPONENT24, s);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                               target.draw_depth.get());
    if (GLenum st = gl.CheckFramebufferStatus(GL_FRAMEBUFFER); st != GL_FRAMEBUFFER_COMPLETE) {
      target = Target{};
      return gl_failure("the " + std::to_string(w) + "x" + std::to_string(h) + " framebuffer" +
                        (samples > 1 ? " with " + std::to_string(samples) + " samples" : "") +
                        " is incomplete (status 0x" + std::to_string(st) + ")");
    }
    if (samples > 1) {
      target.resolve_fbo = gl::Framebuffer::create(gl);
      gl.BindFramebuffer(GL_FRAMEBUFFER, target.resolve_fbo.get());
      storage(target.resolve_color, is_float ? GL_RGBA32F : GL_RGBA8, 0);
      gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                 target.resolve_color.get());
      if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        target = Target{};
        return gl_failure("the MSAA resolve framebuffer is incomplete");
      }
    }
    if (std::string e = gl::drain_errors(gl); !e.empty()) {
      target = Target{};
      return gl_failure("creating the framebuffer failed: " + e);
    }
    target.width = w;
    target.height = h;
    target.samples = samples;
    target.is_float = is_float;
    target.float_samples = float_samples;
    return Ok{};
  }

  Result<gl::Shader> compile(GLenum stage, const std::string& source) {
    gl::Shader shader(gl, gl.CreateShader(stage));
    const char* text = source.c_str();
    gl.ShaderSource(shader.get(), 1, &text, nullptr);
    gl.CompileShader(shader.get());
    GLint ok = GL_FALSE;
    gl.GetShaderiv(shader.get(), GL_COMPILE_STATUS, &ok);
    if (ok != GL_TRUE) {
      GLint len = 0;
      gl.GetShaderiv(shader.get(), GL_INFO_LOG_LENGTH, &len);
      std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
      gl.GetShaderInfoLog(shader.get(), len, nullptr, log.data());
      return make_error(ErrorCode::shader_compile,
                        std::string("built-in ") +
                            (stage == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                            " shader failed to compile: " + log.c_str());
    }
    return shader;
  }

  Result<ProgramEntry*> program_for(const detail::FeatureKey& key, RenderStats& stats) {
    if (auto it = programs.find(key); it != programs.end()) {
      ++stats.shader_hits;
      return &it->second;
    }
    ++stats.shader_misses;
    const auto t0 = Clock::now();
    auto lighting = detail::shader_source("lighting.glsl", shader_dir);
    auto vert = detail::shader_source("builtin_vertex.glsl", shader_dir);
    auto frag = detail::shader_source("builtin_fragment.glsl", shader_dir);
    for (auto* r : {&lighting, &vert, &frag})
      if (!*r) return r->error();
    const std::string head =
        std::string(key.exact_sphere ? "#version 400 core\n" : "#version 330 core\n") +
        key.preamble() + "#line 1 1\n" + lighting.value() + "\n#line 1 2\n";
    const std::string vertex_source = head + vert.value();
    const std::string fragment_source = head + frag.value();
    ProgramEntry entry;
    detail::Sha256Digest cache_key{};
    if (binary_cache.enabled()) {
      cache_key = binary_cache.key({"built-in", vertex_source, fragment_source});
      std::string earlier;
      auto cached = binary_cache.load(cache_key, earlier);
      if (!earlier.empty())
        return gl_failure("GL errors were pending before a program was loaded: " + earlier);
      if (cached) {
        ++stats.shader_cache_hits;
        entry.program = std::move(cached->program);
        stats.compile_ms += ms_since(t0);
        return &insert_program(key, std::move(entry));
      }
      ++stats.shader_cache_misses;
    }
    auto vs = compile(GL_VERTEX_SHADER, vertex_source);
    if (!vs) return vs.error();
    auto fs = compile(GL_FRAGMENT_SHADER, fragment_source);
    if (!fs) return fs.error();
    entry.program = gl::Program::create(gl);
    gl.AttachShader(entry.program.get(), vs->get());
    gl.AttachShader(entry.program.get(), fs->get());
    binary_cache.prepare_for_link(entry.program.get());
    gl.LinkProgram(entry.program.get());
    GLint ok = GL_FALSE;
    gl.GetProgramiv(entry.program.get(), GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) {
      char log[2048] = {};
      gl.GetProgramInfoLog(entry.program.get(), sizeof log, nullptr, log);
      return make_error(ErrorCode::shader_compile,
                        "built-in program " + key.name() + " failed to link: " + log);
    }
    gl.DetachShader(entry.program.get(), vs->get());
    gl.DetachShader(entry.program.get(), fs->get());
    if (binary_cache.enabled())
      if (std::string w = binary_cache.store(cache_key, entry.program.get(), {}); !w.empty())
        warnings.push_back(std::move(w));
    stats.compile_ms += ms_since(t0);
    return &insert_program(key, std::move(entry));
  }

  ProgramEntry& insert_program(const detail::FeatureKey& key, ProgramEntry entry) {
    if (!key.constants.empty()) {
      if (inlined_programs >= kMaxInlinedPrograms) {
        std::erase_if(programs, [](const auto& kv) { return !kv.first.constants.empty(); });
        inlined_programs = 0;
        current_program = 0;  // a new program may reuse a deleted one's name
      }
      ++inlined_programs;
    }
    return programs.emplace(key, std::move(entry)).first->second;
  }

  Result<GpuMesh*> mesh_for(const MeshSource& source, MeshLayout layout, RenderStats& stats) {
    const bool flat = layout == MeshLayout::flat;
    const auto cache_key = std::make_pair(content_hash(source), layout);
    if (auto it = meshes.find(cache_key); it != meshes.end()) {
      ++stats.mesh_hits;
      return &it->second;
    }
    ++stats.mesh_misses;
    const auto t_build = Clock::now();
    auto built = build_mesh(source);
    if (!built) return built.error();
    MeshData& m = built.value();
    stats.scene_ms += ms_since(t_build);

    const auto t0 = Clock::now();
    std::vector<float> vertices;
    if (layout == MeshLayout::custom) {
      vertices.reserve(m.positions.size() * 8);
      for (std::size_t i = 0; i < m.positions.size(); ++i) {
        for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.positions[i][k]));
        vertices.push_back(1.0f);
        for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.normals[i][k]));
        vertices.push_back(0.0f);
      }
    } else if (!flat) {
      vertices.reserve(m.positions.size() * 6);
      for (std::size_t i = 0; i < m.positions.size(); ++i) {
        for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.positions[i][k]));
        for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.normals[i][k]));
      }
    } else {
      // De-indexed: every vertex of a triangle carries the triangle's face normal and
      // centroid, so the vertex stage computes one intensity per triangle.
      vertices.reserve(m.indices.size() * 9);
      for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const glm::dvec3& a = m.positions[m.indices[t]];
        const glm::dvec3& b = m.positions[m.indices[t + 1]];
        const glm::dvec3& c = m.positions[m.indices[t + 2]];
        glm::dvec3 n = glm::cross(b - a, c - a);
        const glm::dvec3 vn =
            m.normals[m.indices[t]] + m.normals[m.indices[t + 1]] + m.normals[m.indices[t + 2]];
        if (glm::dot(n, vn) < 0.0) n = -n;
        const double len = glm::length(n);
        n = len > 0.0 ? n / len : glm::dvec3(0.0);
        const glm::dvec3 centroid = (a + b + c) / 3.0;
        for (const glm::dvec3* p : {&a, &b, &c}) {
          for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>((*p)[k]));
          for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(n[k]));
          for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(centroid[k]));
        }
      }
    }
    if (meshes.size() >= kMaxCachedMeshes) meshes.clear();
    GpuMesh g;
    g.triangles = m.triangle_count();
    const bool closed = layout != MeshLayout::custom && cull_hidden != HiddenFaces::never &&
                        !m.same_position.empty();
    g.vao = gl::VertexArray::create(gl);
    gl.BindVertexArray(g.vao.get());
    g.vertices = gl::Buffer::create(gl);
    gl.BindBuffer(GL_ARRAY_BUFFER, g.vertices.get());
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)),
                  vertices.data(), GL_STATIC_DRAW);
    const GLsizei stride = static_cast<GLsizei>((flat ? 9 : 6) * sizeof(float));
    // A custom layout's attributes are enabled at draw time, at the program's locations.
    for (GLuint attr = 0; layout != MeshLayout::custom && attr < (flat ? 3u : 2u); ++attr) {
      gl.EnableVertexAttribArray(attr);
      gl.VertexAttribPointer(attr, 3, GL_FLOAT, GL_FALSE, stride,
                             reinterpret_cast<const void*>(attr * 3 * sizeof(float)));
    }
    if (!flat) {  // straight from the mesh: no copy (fresh memory costs page faults)
      g.indices = gl::Buffer::create(gl);
      gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.indices.get());
      gl.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                    static_cast<GLsizeiptr>(m.indices.size() * sizeof(std::uint32_t)),
                    m.indices.data(), GL_STATIC_DRAW);
      g.count = static_cast<GLsizei>(m.indices.size());
    } else {
      g.count = static_cast<GLsizei>(vertices.size() / 9);
    }
    if (closed) {  // the positions exactly as uploaded; the mesh is not needed again
      detail::CullMesh& c = g.closed.emplace();
      if (flat) {
        c.vertices.reserve(m.positions.size() * 3);
        for (const glm::dvec3& p : m.positions)
          for (int k = 0; k < 3; ++k) c.vertices.push_back(static_cast<float>(p[k]));
      } else {
        c.vertices = std::move(vertices);
        c.stride = 6;
      }
      c.same_position = std::move(m.same_position);
      c.indices = std::move(m.indices);
      c.deindexed = flat;
    }
    gl.BindVertexArray(0);
    if (std::string e = gl::drain_errors(gl); !e.empty())
      return gl_failure("uploading a mesh failed: " + e);
    stats.upload_ms += ms_since(t0);
    return &meshes.emplace(cache_key, std::move(g)).first->second;
  }

  /// The single place that puts GL into the known state a render starts from.
  void reset_state(const Scene& scene) {
    gl.BindFramebuffer(GL_FRAMEBUFFER, target.draw_fbo.get());
    gl.Viewport(0, 0, scene.width, scene.height);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_BLEND);
    gl.Disable(GL_CULL_FACE);
    gl.FrontFace(GL_CCW);
    gl.PolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    gl.LineWidth(static_cast<GLfloat>(scene.line_width));
    gl.PointSize(static_cast<GLfloat>(scene.point_size));
    if (target.samples > 1) gl.Enable(GL_MULTISAMPLE);
    gl.UseProgram(0);
    current_program = 0;
  }

  static GLint location(ProgramEntry& p, const gl::Api& api, const std::string& name) {
    if (auto it = p.locations.find(name); it != p.locations.end()) return it->second;
    const GLint loc = api.GetUniformLocation(p.program.get(), name.c_str());
    p.locations.emplace(name, loc);
    return loc;
  }

  void set_vec3(ProgramEntry& p, const std::string& name, const glm::dvec3& v) {
    const GLfloat f[3] = {static_cast<GLfloat>(v.x), static_cast<GLfloat>(v.y),
                          static_cast<GLfloat>(v.z)};
    gl.Uniform3fv(location(p, gl, name), 1, f);
  }
  void set_float(ProgramEntry& p, const std::string& name, double v) {
    gl.Uniform1f(location(p, gl, name), static_cast<GLfloat>(v));
  }

  void set_material(ProgramEntry& p, const Material& mat) {
    set_vec3(p, "uMaterial.ambient", mat.ambient);
    const GLfloat diffuse[4] = {
        static_cast<GLfloat>(mat.diffuse.r), static_cast<GLfloat>(mat.diffuse.g),
        static_cast<GLfloat>(mat.diffuse.b), static_cast<GLfloat>(mat.diffuse.a)};
    gl.Uniform4fv(location(p, gl, "uMaterial.diffuse"), 1, diffuse);
    set_vec3(p, "uMaterial.specular", mat.specular);
    set_float(p, "uMaterial.shininess", mat.shininess);
    set_vec3(p, "uMaterial.emission", mat.emission);
  }

  void set_lights(ProgramEntry& p, const detail::Frame& frame, const Scene& scene) {
    set_vec3(p, "uGlobalAmbient", scene.global_ambient);
    int np = 0, nd = 0, ns = 0;
    for (const detail::EyeLight& l : frame.lights) {
      std::string base;
      switch (l.kind) {
        case detail::LightKind::point:
          base = "uPoint[" + std::to_string(np++) + "].";
          set_vec3(p, base + "position", l.position);
          set_vec3(p, base + "attenuation", l.attenuation);
          break;
        case detail::LightKind::parallel:
          base = "uParallel[" + std::to_string(nd++) + "].";
          set_vec3(p, base + "direction", l.direction);
          break;
        case detail::LightKind::spot:
          base = "uSpot[" + std::to_string(ns++) + "].";
          set_vec3(p, base + "position", l.position);
          set_vec3(p, base + "axis", l.direction);
          set_float(p, base + "cos_cutoff", l.cos_cutoff);
          set_float(p, base + "exponent", l.exponent);
          set_vec3(p, base + "attenuation", l.attenuation);
          break;
      }
      set_vec3(p, base + "ambient", l.ambient);
      set_vec3(p, base + "diffuse", l.diffuse);
      set_vec3(p, base + "specular", l.specular);
    }
  }

  detail::FeatureKey key_for(const detail::EyeObject& o, const detail::Frame& frame,
                             const Scene& scene) const {
    detail::FeatureKey key;
    key.shading = o.shading;
    key.reflection = scene.reflection;
    bool light_specular = false;
    for (const detail::EyeLight& l : frame.lights) {
      if (l.kind == detail::LightKind::point) ++key.point_lights;
      if (l.kind == detail::LightKind::parallel) ++key.parallel_lights;
      if (l.kind == detail::LightKind::spot) ++key.spot_lights;
      light_specular = light_specular || l.specular != glm::dvec3(0.0);
    }
    key.specular = light_specular && o.material->specular != glm::dvec3(0.0);
    key.blended = o.blended;
    if (const auto* sphere = std::get_if<SphereMesh>(&o.object->mesh); sphere && sphere->exact) {
      key.exact_sphere = true;
      key.shading = Shading::phong;
    }
    if (inlined_lights &&
        (inline_lighting == InlineLighting::always || key.shading == Shading::phong))
      if (auto material = detail::material_constants(*o.material, scene.global_ambient))
        key.constants = *material + *inlined_lights;
    return key;
  }

  /// Whether this frame's built-in draws get their lighting compiled in: sets
  /// inlined_lights to the frame's light constants, or to nullopt for uniforms. `automatic`
  /// asks for 2^21 of width x height x lights per program the frame needs with constants
  /// (one per distinct material and variant among its per-fragment objects), and for at
  /// most 8 of them, so that a scene of many materials is not worth as many compiles as it
  /// has materials.
  void plan_inlining(const detail::Frame& frame, const Scene& scene) {
    inlined_lights.reset();
    if (inline_lighting == InlineLighting::never) return;
    if (inline_lighting == InlineLighting::automatic) {
      const std::uint64_t work = std::uint64_t(scene.width) * std::uint64_t(scene.height) *
                                 std::max<std::uint64_t>(frame.lights.size(), 1);
      if (work < kInlineWork) return;  // not even one program's worth: most requests
      std::set<std::pair<detail::FeatureKey, const Material*>> programs_needed;
      for (const detail::EyeObject& o : frame.objects) {
        if (custom_shaders(o, scene) != nullptr) continue;
        detail::FeatureKey key = key_for(o, frame, scene);
        if (key.shading == Shading::phong) programs_needed.emplace(std::move(key), o.material);
      }
      if (programs_needed.empty() || programs_needed.size() > kMaxAutoInlinedPrograms ||
          work < kInlineWork * programs_needed.size())
        return;
    }
    inlined_lights = detail::light_constants(frame.lights);
  }

  Result<detail::CustomProgram*> custom_program_for(const CustomShaders& shaders,
                                                    RenderStats& stats) {
    std::string key = custom_key(shaders);
    if (auto it = custom_programs.find(key); it != custom_programs.end()) {
      ++stats.shader_hits;
      return &it->second;
    }
    ++stats.shader_misses;
    const auto t0 = Clock::now();
    detail::CacheUse cache_use;
    auto built = detail::build_custom_program(gl, shaders, newest_glsl, binary_cache, cache_use);
    stats.compile_ms += ms_since(t0);
    if (!cache_use.earlier_errors.empty())
      return gl_failure("GL errors were pending before a program was loaded: " +
                        cache_use.earlier_errors);
    if (!cache_use.warning.empty()) warnings.push_back(std::move(cache_use.warning));
    stats.shader_cache_hits += cache_use.hit ? 1 : 0;
    stats.shader_cache_misses += cache_use.miss ? 1 : 0;
    if (!built) return built.error();
    if (custom_programs.size() >= kMaxCachedCustomPrograms) {
      custom_programs.clear();
      current_program = 0;
    }
    return &custom_programs.emplace(std::move(key), std::move(built.value())).first->second;
  }

  void use_program(GLuint program) {
    if (current_program != program) {
      gl.UseProgram(program);
      current_program = program;
    }
  }

  /// Draws a custom program's object: its mesh fed at the program's attribute locations,
  /// every declared uniform set.
  Status draw_custom(const detail::EyeObject& o, const CustomShaders& shaders,
                     const detail::Frame& frame, const Scene& scene, RenderStats& stats) {
    auto program = custom_program_for(shaders, stats);
    if (!program) return program.error();
    detail::CustomProgram& p = *program.value();
    auto mesh = mesh_for(o.object->mesh, MeshLayout::custom, stats);
    if (!mesh) return mesh.error();
    GpuMesh& g = *mesh.value();
    use_program(p.program.get());
    warnings.insert(warnings.end(), p.warnings.begin(), p.warnings.end());
    const detail::DrawInputs inputs{&scene, &frame, &o};
    if (auto s = detail::bind_custom_uniforms(gl, p, shaders, inputs, warnings); !s)
      return s.error();
    gl.BindVertexArray(g.vao.get());
    if (g.fed_position != p.position || g.fed_normal != p.normal) {
      for (GLint old : {g.fed_position, g.fed_normal})
        if (old >= 0) gl.DisableVertexAttribArray(static_cast<GLuint>(old));
      gl.BindBuffer(GL_ARRAY_BUFFER, g.vertices.get());
      const GLsizei stride = static_cast<GLsizei>(8 * sizeof(float));
      const std::pair<GLint, std::size_t> feeds[] = {{p.position, 0}, {p.normal, 4}};
      for (const auto& [loc, offset] : feeds) {
        if (loc < 0) continue;
        gl.EnableVertexAttribArray(static_cast<GLuint>(loc));
        gl.VertexAttribPointer(static_cast<GLuint>(loc), 4, GL_FLOAT, GL_FALSE, stride,
                               reinterpret_cast<const void*>(offset * sizeof(float)));
      }
      g.fed_position = p.position;
      g.fed_normal = p.normal;
    }
    submit(o, g, false);
    stats.triangles += g.triangles;
    return Ok{};
  }

  /// Whether the scene's draws shade every sample of a pixel apart (exact spheres under
  /// MSAA) and come from the built-in shaders only. Such a frame renders into float samples:
  /// with 8-bit samples each would be rounded before the resolve averages them, and the
  /// average rounded again (3x the mean error of one rounding, BENCHMARKS.md). Custom
  /// shaders keep 8-bit samples, which clamp what they write as an 8-bit image would.
  static bool shades_per_sample(const Scene& scene) {
    if (scene.msaa <= 1 || scene.shaders) return false;
    bool exact = false;
    for (const Object& o : scene.objects) {
      if (o.shaders) return false;
      const auto* sphere = std::get_if<SphereMesh>(&o.mesh);
      exact = exact || (sphere != nullptr && sphere->exact);
    }
    return exact;
  }

  /// The shaders an object is drawn with, when they are not the built-in model's.
  static const CustomShaders* custom_shaders(const detail::EyeObject& o, const Scene& scene) {
    if (o.object->shaders) return &*o.object->shaders;
    if (scene.shaders) return &*scene.shaders;
    return nullptr;
  }

  /// Draws the triangles of a closed mesh that are not surely hidden in this view, when the
  /// view allows leaving any out (hidden_faces.hpp); false: draw the whole mesh.
  bool draw_visible(const detail::EyeObject& o, const detail::Frame& frame, const Scene& scene,
                    GpuMesh& g, RenderStats& stats) {
    std::array<float, 34> view;
    for (int i = 0; i < 16; ++i) view[i] = static_cast<float>(o.model_view[i / 4][i % 4]);
    for (int i = 0; i < 16; ++i) view[16 + i] = static_cast<float>(frame.projection[i / 4][i % 4]);
    view[32] = static_cast<float>(scene.width);
    view[33] = static_cast<float>(scene.height);
    if (view != g.visible_view) {
      g.visible_view = view;
      auto indices = detail::visible_triangles(
          *g.closed, {o.model_view, frame.projection, scene.width, scene.height, 24});
      g.visible_count = -1;
      if (!indices) return false;
      if (!g.visible_indices) g.visible_indices = gl::Buffer::create(gl);
      gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.visible_indices.get());
      gl.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                    static_cast<GLsizeiptr>(indices->size() * sizeof(std::uint32_t)),
                    indices->data(), GL_DYNAMIC_DRAW);
      g.visible_count = static_cast<GLsizei>(indices->size());
    } else if (g.visible_count < 0) {
      return false;
    } else {
      gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.visible_indices.get());
    }
    gl.DrawElements(GL_TRIANGLES, g.visible_count, GL_UNSIGNED_INT, nullptr);
    // The element buffer is the vertex array's state: give it back its own.
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.indices ? g.indices.get() : 0);
    stats.hidden_triangles += g.triangles - static_cast<std::uint64_t>(g.visible_count) / 3;
    return true;
  }

  Status draw_object(const detail::EyeObject& o, const detail::Frame& frame, const Scene& scene,
                     RenderStats& stats) {
    if (const CustomShaders* shaders = custom_shaders(o, scene))
      return draw_custom(o, *shaders, frame, scene, stats);
    const detail::FeatureKey key = key_for(o, frame, scene);
    auto program = program_for(key, stats);
    if (!program) return program.error();
    // An exact sphere draws its bounding box as the proxy of the ray cast.
    const MeshSource proxy =
        key.exact_sphere ? MeshSource(CubeMesh{2.0 * std::get<SphereMesh>(o.object->mesh).radius})
                         : MeshSource(CubeMesh{});
    auto mesh =
        mesh_for(key.exact_sphere ? proxy : o.object->mesh,
                 key.shading == Shading::flat ? MeshLayout::flat : MeshLayout::smooth, stats);
    if (!mesh) return mesh.error();
    ProgramEntry& p = *program.value();
    use_program(p.program.get());
    GLfloat m4[16];
    for (int i = 0; i < 16; ++i) m4[i] = static_cast<GLfloat>(o.model_view[i / 4][i % 4]);
    gl.UniformMatrix4fv(location(p, gl, "uModelView"), 1, GL_FALSE, m4);
    for (int i = 0; i < 16; ++i) m4[i] = static_cast<GLfloat>(frame.projection[i / 4][i % 4]);
    gl.UniformMatrix4fv(location(p, gl, "uProjection"), 1, GL_FALSE, m4);
    GLfloat m3[9];
    for (int i = 0; i < 9; ++i) m3[i] = static_cast<GLfloat>(o.normal_matrix[i / 3][i % 3]);
    gl.UniformMatrix3fv(location(p, gl, "uNormalMatrix"), 1, GL_FALSE, m3);
    if (!key.constants.empty()) {
      ++stats.inlined_draws;
    } else {
      set_material(p, *o.material);
      set_lights(p, frame, scene);
    }
    if (key.exact_sphere) {
      const glm::dmat4 inv = glm::inverse(o.model_view);
      for (int i = 0; i < 16; ++i) m4[i] = static_cast<GLfloat>(inv[i / 4][i % 4]);
      gl.UniformMatrix4fv(location(p, gl, "uInvModelView"), 1, GL_FALSE, m4);
      set_float(p, "uSphereRadius", std::get<SphereMesh>(o.object->mesh).radius);
      gl.Uniform1i(location(p, gl, "uOrthographic"),
                   scene.camera.projection == Projection::orthographic ? 1 : 0);
    }

    GpuMesh& g = *mesh.value();
    gl.BindVertexArray(g.vao.get());
    // Closed primitives only (MeshData::same_position): a mesh of a user's may be closed but
    // face inwards, or intersect itself, and then its back faces can be the visible ones.
    // Not an exact sphere's proxy box, which is drawn with its front faces culled. (`closed`
    // is only kept while cull_hidden allows it.)
    if (g.closed && !key.exact_sphere && !o.blended && o.polygon_mode == PolygonMode::fill &&
        draw_visible(o, frame, scene, g, stats)) {
      stats.triangles += g.triangles;
      return Ok{};
    }
    submit(o, g, key.exact_sphere);
    stats.triangles += g.triangles;
    return Ok{};
  }

  /// Draws the bound mesh with the object's polygon mode, blended in two culled passes when
  /// it is transparent.
  void submit(const detail::EyeObject& o, const GpuMesh& g, bool exact_sphere) {
    const GLenum mode = o.polygon_mode == PolygonMode::line    ? GL_LINE
                        : o.polygon_mode == PolygonMode::point ? GL_POINT
                                                               : GL_FILL;
    gl.PolygonMode(GL_FRONT_AND_BACK, mode);
    auto draw = [&] {
      if (g.indices)
        gl.DrawElements(GL_TRIANGLES, g.count, GL_UNSIGNED_INT, nullptr);
      else
        gl.DrawArrays(GL_TRIANGLES, 0, g.count);
    };
    if (exact_sphere) {
      // The far faces of the proxy box cover the sphere even when the eye is inside the box.
      // One pass also when blended: the ray cast shows the sphere's near surface only.
      gl.Enable(GL_CULL_FACE);
      gl.CullFace(GL_FRONT);
      draw();
      gl.Disable(GL_CULL_FACE);
    } else if (o.blended) {
      // Without depth writes, a closed object blends correctly when its far side is drawn
      // before its near side. A mirroring transform turns its winding around.
      gl.FrontFace(glm::determinant(glm::dmat3(o.model_view)) < 0.0 ? GL_CW : GL_CCW);
      gl.Enable(GL_CULL_FACE);
      gl.CullFace(GL_FRONT);
      draw();
      gl.CullFace(GL_BACK);
      draw();
      gl.Disable(GL_CULL_FACE);
      gl.FrontFace(GL_CCW);
    } else {
      draw();
    }
  }

  Status render(const Scene& scene, const RenderOptions& options, RenderOutput& out) {
    out.stats = RenderStats{};
    out.warnings.clear();
    RenderStats& stats = out.stats;
    warnings.clear();
    if (std::string w = binary_cache.take_setup_warning(); !w.empty()) warnings.push_back(w);
    const auto t_scene = Clock::now();
    auto frame = detail::prepare_frame(scene);
    if (!frame) return frame.error();
    if (scene.msaa > context->max_samples())
      return make_error(ErrorCode::limit_exceeded,
                        "msaa " + std::to_string(scene.msaa) + " is more than this context's " +
                            std::to_string(context->max_samples()) + " samples",
                        "/msaa");
    if (scene.width > context->max_image_size() || scene.height > context->max_image_size())
      return make_error(ErrorCode::limit_exceeded,
                        "the image is larger than this context's maximum of " +
                            std::to_string(context->max_image_size()) + " pixels per side",
                        scene.width > context->max_image_size() ? "/width" : "/height");
    stats.scene_ms += ms_since(t_scene);

    if (std::string e = gl::drain_errors(gl); !e.empty())
      return gl_failure("GL errors were pending before the render: " + e);
    if (auto s = ensure_target(scene.width, scene.height, scene.msaa, options.float_output,
                               shades_per_sample(scene));
        !s)
      return s.error();

    const auto t_draw0 = Clock::now();
    reset_state(scene);
    // Clamped as an 8-bit target would store it, also when the target is float.
    const glm::dvec4 bg = glm::clamp(scene.background, 0.0, 1.0);
    gl.ClearColor(static_cast<GLfloat>(bg.r), static_cast<GLfloat>(bg.g),
                  static_cast<GLfloat>(bg.b), static_cast<GLfloat>(bg.a));
    gl.ClearDepth(1.0);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    const detail::Frame& f = frame.value();
    plan_inlining(f, scene);
    double setup_ms = 0;  // compile + upload inside the draw loop, not draw time
    for (std::size_t i = 0; i < f.objects.size(); ++i) {
      if (i == f.first_blended) {
        gl.Enable(GL_BLEND);
        gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        gl.DepthMask(GL_FALSE);
      }
      const double before = stats.compile_ms + stats.upload_ms + stats.scene_ms;
      if (auto s = draw_object(f.objects[i], f, scene, stats); !s) return s.error();
      setup_ms += stats.compile_ms + stats.upload_ms + stats.scene_ms - before;
    }
    gl.BindVertexArray(0);
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_BLEND);
    gl.PolygonMode(GL_FRONT_AND_BACK, GL_FILL);

    GLuint read_fbo = target.draw_fbo.get();
    if (target.samples > 1) {
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, target.draw_fbo.get());
      gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, target.resolve_fbo.get());
      gl.BlitFramebuffer(0, 0, scene.width, scene.height, 0, 0, scene.width, scene.height,
                         GL_COLOR_BUFFER_BIT, GL_NEAREST);
      read_fbo = target.resolve_fbo.get();
    }
    gl.Finish();
    stats.draw_ms = std::max(0.0, ms_since(t_draw0) - setup_ms);

    const auto t_read = Clock::now();
    gl.BindFramebuffer(GL_FRAMEBUFFER, read_fbo);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    const std::size_t w = static_cast<std::size_t>(scene.width);
    const std::size_t h = static_cast<std::size_t>(scene.height);
    out.image.width = scene.width;
    out.image.height = scene.height;
    out.image.rgba.resize(w * h * 4);  // reuses the storage of an earlier render
    if (options.float_output) {
      std::vector<float> raw(w * h * 4);
      gl.ReadPixels(0, 0, scene.width, scene.height, GL_RGBA, GL_FLOAT, raw.data());
      out.float_image.width = scene.width;
      out.float_image.height = scene.height;
      out.float_image.rgba.resize(raw.size());
      for (std::size_t y = 0; y < h; ++y)
        for (std::size_t i = 0; i < w * 4; ++i)
          out.float_image.rgba[y * w * 4 + i] = raw[(h - 1 - y) * w * 4 + i];
      out.image = quantize(out.float_image);
    } else if (pack_invert) {
      gl.PixelStorei(kPackInvertMesa, GL_TRUE);
      gl.ReadPixels(0, 0, scene.width, scene.height, GL_RGBA, GL_UNSIGNED_BYTE,
                    out.image.rgba.data());
      gl.PixelStorei(kPackInvertMesa, GL_FALSE);
    } else {
      readback.resize(w * h * 4);
      gl.ReadPixels(0, 0, scene.width, scene.height, GL_RGBA, GL_UNSIGNED_BYTE, readback.data());
      for (std::size_t y = 0; y < h; ++y)
        std::memcpy(&out.image.rgba[y * w * 4], &readback[(h - 1 - y) * w * 4], w * 4);
    }
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    stats.readback_ms = ms_since(t_read);
    if (std::string e = gl::drain_errors(gl); !e.empty())
      return gl_failure("the render raised GL errors: " + e);
    std::set<std::string> seen;
    for (std::string& warning : warnings)
      if (seen.insert(warning).second) out.warnings.push_back(std::move(warning));
    warnings.clear();
    return Ok{};
  }
};

Renderer::Renderer(Context& context, const RendererOptions& options)
    : impl_(std::make_unique<Impl>(context, options)) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

Result<RenderOutput> Renderer::render(const Scene& scene, const RenderOptions& options) {
  RenderOutput out;
  if (auto s = impl_->render(scene, options, out); !s) return s.error();
  return out;
}

Status Renderer::render(const Scene& scene, RenderOutput& out, const RenderOptions& options) {
  return impl_->render(scene, options, out);
}
std::size_t Renderer::cached_programs() const {
  return impl_->programs.size() + impl_->custom_programs.size();
}

GlProfile required_profile(const Scene& scene) {
  if (scene.shaders && required_profile(*scene.shaders) == GlProfile::compatibility)
    return GlProfile::compatibility;
  for (const Object& o : scene.objects)
    if (o.shaders && required_profile(*o.shaders) == GlProfile::compatibility)
      return GlProfile::compatibility;
  return GlProfile::core;
}
std::size_t Renderer::cached_meshes() const {
  return impl_->meshes.size();
}

}  // namespace shadepipe
