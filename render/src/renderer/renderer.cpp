// The GL renderer's frame. One render: prepare the frame in double on the CPU (scene/frame.hpp),
// make sure the target exists (render_target.hpp), reset GL state in one place, decide
// whether the built-in draws compile their lighting in, draw opaque objects and then blended
// ones back to front, each with its program (builtin_programs.hpp, custom_programs.hpp),
// mesh (mesh_cache.hpp) and textures (texture_cache.hpp), resolve and read back. GL errors
// are checked after each step of each draw, so that one names the object, the step and the
// likely cause (draw_errors.hpp). The caches live in Renderer::Impl, never in globals.
#include <shadepipe/renderer.hpp>

#include <shadepipe/mesh.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <functional>
#include <optional>
#include <set>
#include <utility>

#include <shadepipe/json/json_text.hpp>
#include <shadepipe/json/messages.hpp>

#include "context/context_impl.hpp"
#include "gl/gl_api.hpp"
#include "program/builtin_programs.hpp"
#include "program/custom_programs.hpp"
#include "program/program_cache.hpp"
#include "program/samplers.hpp"
#include "program/shader_variant.hpp"
#include "renderer/draw_errors.hpp"
#include "renderer/inline_lighting.hpp"
#include "renderer/mesh_cache.hpp"
#include "renderer/render_target.hpp"
#include "renderer/texture_cache.hpp"
#include "scene/frame.hpp"
#include "stopwatch.hpp"

namespace shadepipe {

namespace {

/// InlineLighting::automatic: the width x height x lights of per-fragment drawing with the
/// same values (one program's worth) that pays for compiling them in, summed over the
/// frames that drew them: one frame of 1024 x 1024 with two lights, or S1's 512 x 512 with
/// one light at its 8th request ...
constexpr std::uint64_t kInlineWork = std::uint64_t{1} << 21;
/// ... the most such programs in one frame (each costs a compile; a frame of many materials
/// keeps uniforms however large it is) ...
constexpr std::size_t kMaxAutoInlinedPrograms = 8;
/// ... and how many programs' sums the renderer keeps (the least recently drawn goes).
constexpr std::size_t kRememberedPrograms = 64;

/// The context's newest GLSL as a number, e.g. 450 for "4.50" or "4.50 (Compatibility
/// Profile) Mesa ..."; 0 when it does not start with major.minor.
int glsl_number(const std::string& v) {
  if (v.size() >= 4 && std::isdigit(static_cast<unsigned char>(v[0])) && v[1] == '.')
    return (v[0] - '0') * 100 + std::atoi(v.c_str() + 2);
  return 0;
}

/// Whether the scene's draws shade every sample of a pixel apart (exact spheres under
/// MSAA) and come from the built-in shaders only. Such a frame renders into float samples:
/// with 8-bit samples each would be rounded before the resolve averages them, and the
/// average rounded again (3x the mean error of one rounding, BENCHMARKS.md). Custom
/// shaders keep 8-bit samples, which clamp what they write as an 8-bit image would.
bool shades_per_sample(const Scene& scene) {
  if (scene.msaa <= 1 || scene.shaders) return false;
  bool exact = false;
  for (const Object& o : scene.objects) {
    if (o.shaders) return false;
    const auto* sphere = std::get_if<SphereMesh>(&o.mesh);
    exact = exact || (sphere != nullptr && sphere->exact);
  }
  return exact;
}

/// Whether a mesh source has per-vertex colours (only inline meshes can: the tessellated
/// primitives have none).
bool has_colors(const MeshSource& mesh) {
  const auto* m = std::get_if<InlineMesh>(&mesh);
  return m != nullptr && !m->colors.empty();
}

/// How GL error messages and paths name an object of the scene.
detail::GlSubject subject_of(const detail::EyeObject& o, const Scene& scene, bool custom) {
  const std::string i = std::to_string(o.object - scene.objects.data());
  return {"/objects/" + i,
          "object " + i + (o.object->name.empty() ? "" : " (\"" + o.object->name + "\")"), custom};
}

/// The shaders an object is drawn with, when they are not the built-in model's.
const CustomShaders* custom_shaders(const detail::EyeObject& o, const Scene& scene) {
  if (o.object->shaders) return &*o.object->shaders;
  if (scene.shaders) return &*scene.shaders;
  return nullptr;
}

}  // namespace

struct Renderer::Impl {
  Context* context;
  const gl::Api& gl;
  InlineLighting inline_lighting;
  /// The light constants of the frame in progress when its draws compile their lighting
  /// in (plan_inlining), else nullopt.
  std::optional<std::string> inlined_lights;
  /// The programs with constants that recent frames could have used (kRememberedPrograms,
  /// least recent first): a hash of their preamble and constants, and the work drawn with
  /// them so far (plan_inlining).
  struct RecentProgram {
    std::size_t hash = 0;
    std::uint64_t work = 0;
  };
  std::deque<RecentProgram> recent_programs;
  /// The frame in progress lies within detail::bounded_range.
  bool bounded_range = false;
  /// This render's RenderOptions::unclamped (float output only).
  bool unclamped = false;
  detail::ProgramBinaryCache binary_cache;
  detail::BuiltinPrograms builtin_programs;
  detail::CustomPrograms custom_programs;
  detail::MeshCache meshes;
  detail::TextureCache textures;
  detail::RenderTarget target;
  GLint max_texture_units = 0;  ///< GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS
  GLuint current_program = 0;
  std::vector<std::string> warnings;    ///< of the render in progress
  std::vector<std::string> interfaces;  ///< of the render in progress (RenderOutput)
  /// Scene textures a draw of the render in progress read (by a material or a sampler).
  std::set<std::string> textures_read;

  Impl(Context& c, const RendererOptions& options)
      : context(&c),
        gl(c.impl().gl),
        inline_lighting(options.inline_lighting),
        binary_cache(c.impl().gl, options.shader_cache_dir, options.shader_cache_max_bytes),
        builtin_programs(c.impl().gl, binary_cache),
        custom_programs(c.impl().gl, binary_cache, glsl_number(c.glsl_version())),
        meshes(c.impl().gl, options.cull_hidden),
        textures(c.impl().gl),
        target(c.impl().gl) {
    gl.GetIntegerv(GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS, &max_texture_units);
  }

  Error gl_failure(const std::string& what) { return make_error(ErrorCode::gl_error, what); }

  /// The GL errors raised since the last check, as the failure of `stage` of `subject`.
  Status check(detail::GlStage stage, const detail::GlSubject& subject) const {
    const std::vector<GLenum> errors = gl::take_errors(gl);
    if (errors.empty()) return Ok{};
    return detail::gl_stage_error(errors, stage, subject);
  }

  /// The single place that puts GL into the known state a render starts from.
  void reset_state(const Scene& scene) {
    gl.BindFramebuffer(GL_FRAMEBUFFER, target.draw_framebuffer());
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
    if (target.multisampled()) gl.Enable(GL_MULTISAMPLE);
    gl.UseProgram(0);
    current_program = 0;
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
    key.vertex_color = has_colors(o.object->mesh);
    key.diffuse_texture = !o.material->diffuse_texture.empty();
    key.exposure = scene.exposure != 1.0;
    key.unclamped = unclamped;
    if (const auto* sphere = std::get_if<SphereMesh>(&o.object->mesh); sphere && sphere->exact) {
      key.exact_sphere = true;
      key.shading = Shading::phong;
    }
    // Meshes only (an exact sphere's normal scales with its radius), through a normal matrix
    // (largest entry 1) whose determinant bounds its least singular value below by 1e-6.
    key.bounded_range = bounded_range && key.shading == Shading::phong && !key.exact_sphere &&
                        std::fabs(glm::determinant(o.normal_matrix)) >= 1e-5;
    if (inlined_lights &&
        (inline_lighting == InlineLighting::always || key.shading == Shading::phong))
      if (auto material = detail::material_constants(*o.material, scene.global_ambient))
        key.constants = *material + *inlined_lights;
    return key;
  }

  /// Whether this frame's built-in draws get their lighting compiled in: sets
  /// inlined_lights to the frame's light constants, or to nullopt for uniforms. `automatic`
  /// asks for at most 8 programs with constants (one per distinct material and variant
  /// among the frame's per-fragment objects), so that a scene of many materials is not worth
  /// as many compiles as it has materials, and for 2^21 of width x height x lights per
  /// program, this frame's share added to what earlier frames drew with the same values
  /// (add_work): a large frame compiles at once, a small one once its values have repeated
  /// enough to pay for the compile, and values seen once never do. The two paths give the
  /// same bits (shaders/lighting.glsl), so the choice is invisible in the image.
  void plan_inlining(const detail::Frame& frame, const Scene& scene) {
    inlined_lights.reset();
    if (inline_lighting == InlineLighting::never) return;
    const bool automatic = inline_lighting == InlineLighting::automatic;
    std::set<std::pair<detail::FeatureKey, const Material*>> programs_needed;
    if (automatic) {
      for (const detail::EyeObject& o : frame.objects) {
        if (custom_shaders(o, scene) != nullptr) continue;
        detail::FeatureKey key = key_for(o, frame, scene);
        if (key.shading == Shading::phong) programs_needed.emplace(std::move(key), o.material);
        if (programs_needed.size() > kMaxAutoInlinedPrograms) return;  // uniforms, whatever
      }
      if (programs_needed.empty()) return;
    }
    // Made once the frame may compile in, and handed to add_work and to the frame.
    std::optional<std::string> lights = detail::light_constants(frame.lights);
    if (!lights) return;  // a value a constant cannot hold: uniforms
    if (automatic) {
      const std::uint64_t work = std::uint64_t(scene.width) * std::uint64_t(scene.height) *
                                 std::max<std::uint64_t>(frame.lights.size(), 1);
      if (!add_work(programs_needed, work / programs_needed.size(), *lights, scene)) return;
    }
    inlined_lights = std::move(lights);
  }

  /// Adds `share` to the work drawn with each program of `programs` (a new one starts at 0,
  /// and becomes the most recent) and says whether every one has reached kInlineWork, for
  /// the frame's light constants `lights`. False when some material value cannot be compiled
  /// in (the frame keeps uniforms then anyway).
  bool add_work(const std::set<std::pair<detail::FeatureKey, const Material*>>& programs,
                std::uint64_t share, const std::string& lights, const Scene& scene) {
    bool all_paid = true;
    for (const auto& [key, material] : programs) {
      const std::optional<std::string> values =
          detail::material_constants(*material, scene.global_ambient);
      if (!values) return false;
      RecentProgram p{std::hash<std::string>{}(key.preamble() + *values + lights), 0};
      const auto at = std::find_if(recent_programs.begin(), recent_programs.end(),
                                   [&](const RecentProgram& r) { return r.hash == p.hash; });
      if (at != recent_programs.end()) {
        p.work = at->work;
        recent_programs.erase(at);
      }
      p.work = std::min(p.work + share, kInlineWork);
      all_paid = all_paid && p.work >= kInlineWork;
      recent_programs.push_back(p);
      if (recent_programs.size() > kRememberedPrograms) recent_programs.pop_front();
    }
    return all_paid;
  }

  /// Binds `program` unless it is bound already. A cache that deleted programs may have
  /// given a new one the name of the bound one, so the bound name is then forgotten.
  void use_program(GLuint program) {
    // Both asked, so that neither keeps its flag for a later draw.
    const bool builtin_evicted = builtin_programs.take_evicted();
    const bool custom_evicted = custom_programs.take_evicted();
    if (builtin_evicted || custom_evicted) current_program = 0;
    if (current_program != program) {
      gl.UseProgram(program);
      current_program = program;
    }
  }

  /// Draws a custom program's object: its mesh fed at the program's attribute locations,
  /// every declared uniform set, every sampler's unit given a texture of its type.
  Status draw_custom(const detail::EyeObject& o, const CustomShaders& shaders,
                     const detail::Frame& frame, const Scene& scene, RenderStats& stats) {
    const detail::GlSubject subject = subject_of(o, scene, true);
    auto program = custom_programs.get(shaders, stats, warnings);
    if (!program) return program.error();
    detail::CustomProgram& p = *program.value();
    auto mesh = meshes.get(o.object->mesh, detail::MeshLayout::custom, stats, subject);
    if (!mesh) return mesh.error();
    detail::GpuMesh& g = *mesh.value();
    use_program(p.program.get());
    warnings.insert(warnings.end(), p.warnings.begin(), p.warnings.end());
    if (!p.units_assigned) {
      if (p.samplers.size() > static_cast<std::size_t>(max_texture_units))
        return make_error(ErrorCode::limit_exceeded,
                          "the program declares " + std::to_string(p.samplers.size()) +
                              " samplers (array elements counted), more than this context's " +
                              std::to_string(max_texture_units) + " texture units",
                          shaders.path);
      detail::assign_units(gl, p.samplers);
      p.units_assigned = true;
    }
    if (auto s = detail::check_sampler_uniforms(p.samplers, shaders); !s) return s.error();
    detail::add_interface_names(interfaces, p.interfaces);
    const detail::DrawInputs inputs{&scene, &frame, &o};
    if (auto s = detail::bind_custom_uniforms(gl, p, shaders, inputs, warnings); !s)
      return s.error();
    if (scene.exposure != 1.0)
      warnings.push_back("\"exposure\" " + json_reader::format_number(scene.exposure) +
                         " scales the built-in model's colours only: objects drawn with custom "
                         "shaders are written as their programs compute them");
    if (auto s = check(detail::GlStage::program, subject); !s) return s;
    if (auto s = bind_samplers(p, scene, stats); !s) return s;
    if (auto s = check(detail::GlStage::textures, subject); !s) return s;
    gl.BindVertexArray(g.vao.get());
    g.feed(gl, p.position, p.normal, p.color, p.texcoord);
    submit(o, g, false);
    count(g, stats);
    return check(detail::GlStage::draw, subject);
  }

  /// Binds to every sampler's unit its texture: the scene's of its name, else the default
  /// of its type (samplers.hpp). All are made before any is bound.
  Status bind_samplers(const detail::CustomProgram& p, const Scene& scene, RenderStats& stats) {
    if (p.samplers.empty()) return Ok{};
    std::vector<GLuint> names;
    names.reserve(p.samplers.size());
    for (const detail::SamplerSlot& slot : p.samplers) {
      const Texture* texture = detail::texture_for(slot, scene, warnings);
      if (texture != nullptr) {
        auto cached = textures.get(slot.name, *texture, stats);
        if (!cached) return cached.error();
        textures_read.insert(slot.name);
        names.push_back(cached->name);
      } else {
        auto name = textures.fallback(slot.type);
        if (!name) return name.error();
        names.push_back(name.value());
      }
    }
    for (std::size_t i = 0; i < names.size(); ++i) {
      gl.ActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(p.samplers[i].unit));
      gl.BindTexture(p.samplers[i].type.target, names[i]);
    }
    gl.ActiveTexture(GL_TEXTURE0);
    return Ok{};
  }

  /// Adds a drawn mesh's primitives to the statistics.
  static void count(const detail::GpuMesh& g, RenderStats& stats) {
    stats.triangles += g.triangles;
    stats.lines += g.lines;
    stats.points += g.points;
  }

  Status draw_object(const detail::EyeObject& o, const detail::Frame& frame, const Scene& scene,
                     RenderStats& stats) {
    if (const CustomShaders* shaders = custom_shaders(o, scene))
      return draw_custom(o, *shaders, frame, scene, stats);
    const detail::GlSubject subject = subject_of(o, scene, false);
    const detail::FeatureKey key = key_for(o, frame, scene);
    auto program = builtin_programs.get(key, stats, warnings);
    if (!program) return program.error();
    // An exact sphere draws its bounding box as the proxy of the ray cast.
    const MeshSource proxy =
        key.exact_sphere ? MeshSource(CubeMesh{2.0 * std::get<SphereMesh>(o.object->mesh).radius})
                         : MeshSource(CubeMesh{});
    auto mesh = meshes.get(
        key.exact_sphere ? proxy : o.object->mesh,
        key.shading == Shading::flat ? detail::MeshLayout::flat : detail::MeshLayout::smooth, stats,
        subject);
    if (!mesh) return mesh.error();
    std::optional<detail::CachedTexture> diffuse_texture;
    if (key.diffuse_texture) {
      const std::string& name = o.material->diffuse_texture;
      auto texture = textures.get(name, scene.textures.at(name), stats);
      if (!texture) return texture.error();
      diffuse_texture = texture.value();
      textures_read.insert(name);
    }
    detail::BuiltinProgram& p = *program.value();
    use_program(p.name());
    p.set_transforms(o.model_view, frame.projection, o.normal_matrix);
    if (!key.constants.empty()) {
      ++stats.inlined_draws;
    } else {
      p.set_material(*o.material);
      p.set_lights(frame, scene.global_ambient);
    }
    if (key.exact_sphere)
      p.set_exact_sphere(o.model_view, std::get<SphereMesh>(o.object->mesh).radius,
                         frame.camera.projection == Projection::orthographic);
    if (key.diffuse_texture) p.set_texture_transform(o.material->diffuse_texture_transform);
    if (key.exposure) p.set_exposure(scene.exposure);
    if (auto s = check(detail::GlStage::program, subject); !s) return s;

    detail::GpuMesh& g = *mesh.value();
    if (!o.blended && (g.translucent_colors || (diffuse_texture && !diffuse_texture->opaque)))
      warnings.push_back(subject.what + ": " +
                         (g.translucent_colors ? std::string("some of its vertex colours have")
                                               : "its texture \"" + o.material->diffuse_texture +
                                                     "\" has texels with") +
                         " alpha below 1, but its material \"" + o.object->material +
                         "\" is opaque (diffuse alpha 1), and an opaque material writes alpha "
                         "1; give the material a diffuse alpha below 1 to blend");
    if (diffuse_texture) {
      gl.ActiveTexture(GL_TEXTURE0);
      gl.BindTexture(GL_TEXTURE_2D, diffuse_texture->name);
      if (!g.texcoords)
        warnings.push_back(subject.what + " has material \"" + o.object->material +
                           "\" with the diffuse texture \"" + o.material->diffuse_texture +
                           "\", but its mesh has no texture coordinates: the texture is sampled "
                           "at (0, 0) (after its transform), one colour for the whole object; "
                           "give the mesh \"texcoords\"");
      if (auto s = check(detail::GlStage::textures, subject); !s) return s;
    }
    gl.BindVertexArray(g.vao.get());
    if (key.diffuse_texture) g.feed_missing_texcoords(gl);
    // Closed primitives only (MeshData::same_position): a mesh of a user's may be closed but
    // face inwards, or intersect itself, and then its back faces can be the visible ones.
    // Not an exact sphere's proxy box, which is drawn with its front faces culled. (`closed`
    // is only kept while cull_hidden allows it.)
    if (g.closed && !key.exact_sphere && !o.blended && o.polygon_mode == PolygonMode::fill &&
        g.draw_visible(gl, o.model_view, frame.projection, scene.width, scene.height,
                       stats.hidden_triangles)) {
      count(g, stats);
      return check(detail::GlStage::draw, subject);
    }
    submit(o, g, key.exact_sphere);
    count(g, stats);
    return check(detail::GlStage::draw, subject);
  }

  /// Draws the bound mesh with the object's polygon mode, blended in two culled passes when
  /// it is transparent. Lines and points are drawn once as they are: the polygon mode and
  /// face culling concern triangles only.
  void submit(const detail::EyeObject& o, const detail::GpuMesh& g, bool exact_sphere) {
    if (g.mode != GL_TRIANGLES) {
      g.draw(gl);
      return;
    }
    const GLenum mode = o.polygon_mode == PolygonMode::line    ? GL_LINE
                        : o.polygon_mode == PolygonMode::point ? GL_POINT
                                                               : GL_FILL;
    gl.PolygonMode(GL_FRONT_AND_BACK, mode);
    if (exact_sphere) {
      // The far faces of the proxy box cover the sphere even when the eye is inside the box.
      // One pass also when blended: the ray cast shows the sphere's near surface only.
      gl.Enable(GL_CULL_FACE);
      gl.CullFace(GL_FRONT);
      g.draw(gl);
      gl.Disable(GL_CULL_FACE);
    } else if (o.blended) {
      // Without depth writes, a closed object blends correctly when its far side is drawn
      // before its near side. A mirroring transform turns its winding around.
      gl.FrontFace(glm::determinant(glm::dmat3(o.model_view)) < 0.0 ? GL_CW : GL_CCW);
      gl.Enable(GL_CULL_FACE);
      gl.CullFace(GL_FRONT);
      g.draw(gl);
      gl.CullFace(GL_BACK);
      g.draw(gl);
      gl.Disable(GL_CULL_FACE);
      gl.FrontFace(GL_CCW);
    } else {
      g.draw(gl);
    }
  }

  Status render(const Scene& scene, const RenderOptions& options, RenderOutput& out) {
    out.stats = RenderStats{};
    out.warnings.clear();
    out.interfaces.clear();
    out.depth.clear();
    unclamped = options.float_output && options.unclamped;
    RenderStats& stats = out.stats;
    warnings.clear();
    textures_read.clear();
    textures.begin_render();
    interfaces.clear();
    if (std::string w = binary_cache.take_setup_warning(); !w.empty()) warnings.push_back(w);
    const detail::Stopwatch t_scene;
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
    stats.scene_ms += t_scene.ms();

    if (std::string e = gl::drain_errors(gl); !e.empty())
      return gl_failure("GL errors were pending before the render: " + e);
    if (auto s = target.ensure(scene.width, scene.height, scene.msaa, options.float_output,
                               shades_per_sample(scene));
        !s)
      return s.error();

    const detail::Stopwatch t_draw0;
    reset_state(scene);
    // Clamped as an 8-bit target would store it, also when the target is float.
    const glm::dvec4 bg = glm::clamp(scene.background, 0.0, 1.0);
    gl.ClearColor(static_cast<GLfloat>(bg.r), static_cast<GLfloat>(bg.g),
                  static_cast<GLfloat>(bg.b), static_cast<GLfloat>(bg.a));
    gl.ClearDepth(1.0);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (auto s = check(detail::GlStage::setup, {}); !s) return s;

    const detail::Frame& f = frame.value();
    bounded_range = detail::bounded_range(f);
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
    target.resolve();
    gl.Finish();
    stats.draw_ms = std::max(0.0, t_draw0.ms() - setup_ms);

    const detail::Stopwatch t_read;
    target.read_back(options.float_output, out.image, out.float_image);
    if (options.depth) target.read_depth(f.projection, out.depth);
    stats.readback_ms = t_read.ms();
    if (auto s = check(detail::GlStage::readback, {}); !s) return s;
    for (const auto& [name, texture] : scene.textures)
      if (!textures_read.contains(name))
        warnings.push_back("texture \"" + name + "\" (" + pointer_append("/textures", name) +
                           ") is read by no material of an object drawn with the built-in model "
                           "and by no sampler of that name: it is not used");
    std::set<std::string> seen;
    for (std::string& warning : warnings)
      if (seen.insert(warning).second) out.warnings.push_back(std::move(warning));
    warnings.clear();
    out.interfaces = std::move(interfaces);
    interfaces.clear();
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
  return impl_->builtin_programs.size() + impl_->custom_programs.size();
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
