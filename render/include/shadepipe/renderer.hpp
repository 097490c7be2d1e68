// The GL renderer: turns a Scene into an Image on a Context, with the built-in shading
// models (docs/MODEL.md). It keeps warm caches between calls: compiled shader variants by
// feature key, uploaded meshes by content hash, uploaded textures by content and sampler
// state, the last framebuffer.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <shadepipe/context.hpp>
#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe {

/// Where one render spent its time, and what the caches did.
struct RenderStats {
  double scene_ms = 0;     ///< validation, matrices, light transforms, mesh building
  double compile_ms = 0;   ///< shader compile + link (0 on cache hits)
  double upload_ms = 0;    ///< vertex/index uploads (0 on cache hits)
  double draw_ms = 0;      ///< clear, draw calls, MSAA resolve, up to glFinish
  double readback_ms = 0;  ///< glReadPixels and row flip
  int shader_hits = 0, shader_misses = 0;
  /// Programs the shader cache (RendererOptions::shader_cache_dir) supplied from disk
  /// instead of compiling them, and programs it did not have (compiled, then stored).
  /// Both stay 0 without a shader cache, and on in-memory hits.
  int shader_cache_hits = 0, shader_cache_misses = 0;
  int mesh_hits = 0, mesh_misses = 0;
  /// Primitives drawn: triangles, and the lines and points of meshes of those topologies
  /// (line loops and strips counted as the lines they expand to).
  std::uint64_t triangles = 0, lines = 0, points = 0;
  /// Built-in draws whose material and lights were compiled into the program as constants
  /// (RendererOptions::inline_lighting) rather than read from uniforms.
  int inlined_draws = 0;
  /// Triangles of closed primitives left out as surely hidden behind the same mesh's near
  /// side (RendererOptions::cull_hidden); `triangles` still counts them.
  std::uint64_t hidden_triangles = 0;
};

/// Whether the built-in shaders read the material and the lights from uniforms, or have
/// their values compiled in as constants. Compiled in, the compiler folds every product and
/// test of them: on llvmpipe the per-fragment phong shader with several lights costs about
/// half as much (BENCHMARKS.md), and the image is the same to within one 8-bit level. The
/// price is a compile (and the driver's code generation at the first draw) for every
/// distinct set of values, e.g. for each camera position when lights are in world space.
enum class InlineLighting {
  /// Compiled in where the shading work outweighs the compiles: the per-fragment (phong or
  /// exact sphere) draws of a frame that needs at most 8 programs with constants (one per
  /// distinct material among those objects), once the width x height x lights drawn with
  /// each program's values reaches 2^21 (1024x1024 with two lights, 512x512 with eight),
  /// this frame's share (its work over the number of programs) added to what this
  /// renderer's earlier frames drew with them (the last 64 programs are remembered). So a
  /// large frame compiles at once, a small one once its values have repeated enough to pay
  /// for the compile, and values seen once never pay one. The two paths give the same bits
  /// (shaders/lighting.glsl; tested on llvmpipe), so the image does not depend on what the
  /// renderer drew before.
  automatic,
  always,  ///< every built-in draw (per fragment or per vertex)
  never,   ///< uniforms only: one program per feature key, whatever the values
};

/// Whether the far sides of closed primitives are drawn. On llvmpipe every rasterised
/// triangle costs its shading whatever the depth test decides (under MSAA always), so a
/// sphere's hidden half costs as much as its visible one (S2: 253 ms with it, 103 without).
/// GL's back-face culling would change the silhouette (a back face covers a few of its
/// samples); this leaves out only back faces at least two rings of triangles away from
/// any face towards the eye or edge-on, found on the CPU per view, and draws the rest in
/// the same order, so the image is the one the whole mesh gives (tested byte for byte).
enum class HiddenFaces {
  /// Opaque filled tessellated spheres (not exact ones), cubes and tori drawn with the
  /// built-in shaders, in views where the whole mesh lies between the near and far planes
  /// and the depth buffer separates its two sides (a depth step under 1/1000 of its size).
  automatic,
  never,  ///< every triangle is drawn
};

/// How a Renderer is set up; fixed for its life.
struct RendererOptions {
  /// Where linked programs are kept between processes (glGetProgramBinary), so that a
  /// second cold start skips GLSL compilation; empty: no disk cache. Created when missing.
  /// Files are named by a SHA-256 of the driver and the program's sources; they are
  /// written atomically, so processes may share the directory. A corrupt, truncated or
  /// foreign file is recompiled and replaced; a directory that cannot be written costs one
  /// warning (RenderOutput::warnings), never a render. A no-op on contexts without program
  /// binary formats (Mesa has none when its own disk cache is disabled), also with a warning.
  std::string shader_cache_dir;
  /// The directory's bound: when a store takes it past this, the oldest files go until it
  /// holds 3/4 of it. A single program larger than half of it is not stored.
  std::uint64_t shader_cache_max_bytes = std::uint64_t{64} << 20;
  /// Values the built-in shaders may compile in (InlineLighting). Whatever the setting, a
  /// draw keeps uniforms when a value would not survive as a constant exactly: not finite
  /// in float, subnormal, or outside 1e-12..1e12 in magnitude (the extremes of
  /// api/NUMERICS.md are computed at run time, as tested).
  InlineLighting inline_lighting = InlineLighting::automatic;
  HiddenFaces cull_hidden = HiddenFaces::automatic;
};

struct RenderOptions {
  /// Also read the image back as floats before quantising (RGBA32F target), for the
  /// stability checks: lets a test see NaN or Inf that 8 bits would hide.
  bool float_output = false;
  /// With float_output: the built-in shaders write the shaded colour (times the exposure)
  /// as it is, before its clamp to [0, 1], so values above 1 survive (EXR output). Custom
  /// shaders write what they write either way. The 8-bit image is still the clamped one.
  bool unclamped = false;
  /// Also read the depth buffer back into RenderOutput::depth: for each pixel the eye-space
  /// distance along the view axis (positive, in scene units), +infinity where nothing was
  /// drawn. Computed in double from the 24-bit depth buffer and the frame's projection;
  /// under MSAA the depth of one sample of each pixel (GL's depth resolve).
  bool depth = false;
};

struct RenderOutput {
  Image image;
  FloatImage float_image;    ///< filled when RenderOptions::float_output
  std::vector<float> depth;  ///< RenderOptions::depth: width * height, top row first
  RenderStats stats;
  /// Things a caller should know that did not stop the render, once each: uniforms of a
  /// custom program that nothing set, attributes nothing feeds, samplers without a texture,
  /// textures nothing reads, a texture on a mesh without texture coordinates, compile
  /// warnings.
  std::vector<std::string> warnings;
  /// The interfaces the render's custom programs were bound through, detected from what
  /// each declares (api/SHADERS.md): "lecture", "modern", "angel", "learnopengl", or "none"
  /// for a program that declares no name of any; each once, in that order. Empty when every
  /// object was drawn with the built-in model.
  std::vector<std::string> interfaces;
};

class Renderer {
 public:
  /// The renderer uses (and must outlive neither) the given current context.
  explicit Renderer(Context& context, const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// Renders the scene. Fails on an invalid scene (invalid_request with a path), on limits
  /// the context cannot meet (msaa, size, a texture larger than GL_MAX_TEXTURE_SIZE:
  /// limit_exceeded at "/textures/NAME"), and on any GL error or incomplete framebuffer:
  /// a wrong image is never returned silently. A GL error raised while drawing an object
  /// names the object (its path, "/objects/2"), the step and the likely cause. Custom shaders
  /// (Scene::shaders, Object::shaders) are compiled as written on this context: a source whose
  /// profile (required_profile) this context lacks fails with the driver's shader_compile error; a
  /// request value that does not fit a uniform's declared type fails with invalid_request naming it
  /// ("/shaders/uniforms/NAME").
  Result<RenderOutput> render(const Scene& scene, const RenderOptions& options = {});

  /// Renders like render() above into `out`, reusing the storage its image (and float
  /// image) had from an earlier call: a caller rendering many images of one size touches no
  /// fresh memory, which costs a page fault per 4 KiB (about 20 microseconds each on some
  /// virtual machines: 5 ms per MiB). Fails as above; `out` then holds no usable image.
  Status render(const Scene& scene, RenderOutput& out, const RenderOptions& options = {});

  /// Number of cached shader programs and meshes (for tests and `info`).
  std::size_t cached_programs() const;
  std::size_t cached_meshes() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// The context profile a scene's custom shaders need (compatibility when any of them does:
/// no #version, a version below 140, or the compatibility keyword); core for built-in
/// shading only.
GlProfile required_profile(const Scene& scene);

}  // namespace shadepipe
