// What a render worker does with a parsed request: render it on its warm context (or with
// the float64 reference renderer when the request asks) and encode the PNG; for "op":
// "compare", render the candidate and the reference configuration and compare them. Shared
// by the one-shot `render` and `compare` commands and the service's workers.
//
// Custom shaders choose the context profile (shadepipe::required_profile): the service
// holds its core context from the start and creates a compatibility one of the same backend
// the first time a request's shaders need it (no #version, a version below 140, or the
// compatibility keyword), then keeps both warm.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <shadepipe/compare.hpp>
#include <shadepipe/context.hpp>
#include <shadepipe/image_codec.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/renderer.hpp>

#include "protocol/render_result.hpp"
#include "protocol/request.hpp"

namespace shadepipe::server {

class RenderService {
 public:
  /// Creates the GL context now (so start-up failures surface at once), unless
  /// `with_context` is false: then only "backend": "reference" requests can be served.
  /// `renderer` configures both renderers (the shader cache).
  static Result<std::unique_ptr<RenderService>> create(const ContextOptions& options,
                                                       bool with_context = true,
                                                       const RendererOptions& renderer = {});
  ~RenderService();
  RenderService(const RenderService&) = delete;
  RenderService& operator=(const RenderService&) = delete;

  Result<RenderResult> render(const Request& request);
  /// render() up to its image, without the encoding, for a caller that encodes on another
  /// thread (the worker's encode stage, while the next request draws): the result less its
  /// png and encode_ms. The image stays in the service until take_image(). Only for PNG
  /// output (request.output.format == ImageFormat::png).
  Result<RenderResult> draw_only(const Request& request);
  /// Swaps the image of the last render with `spare`: the caller has the image, the service
  /// keeps spare's storage for the next draw to read back into (no copy, no allocation).
  void take_image(Image& spare) { std::swap(spare, outputs_[0].image); }
  /// The PNG options this service encodes `output` with (png_options, and whether the
  /// encoder may use its helper thread: set_parallel_encode).
  PngOptions png_options_for(const OutputOptions& output) const;
  /// Encodes `image` as a PNG into result.png, timing it into result.encode_ms.
  static Status encode_png_into(PngEncoder& encoder, const Image& image, const PngOptions& options,
                                RenderResult& result);
  /// Renders request.scene and request.compare->reference and compares them. Fails as
  /// render does (the reference's errors with paths under "/reference"), and when the two
  /// configurations render images of different sizes.
  Result<CompareOutcome> compare(const Request& request);

  /// Creates the context of `profile` now rather than on first need (the compatibility one;
  /// the core one always exists). Fails as a request needing it would.
  Status prepare(GlProfile profile);

  /// The GL context, or nullptr when created without one.
  Context* context() { return context_.get(); }

  /// Whether PNG encoding may use a helper thread (PngOptions::parallel; on by default).
  /// A service whose workers already fill every core turns it off.
  void set_parallel_encode(bool on) { parallel_encode_ = on; }

 private:
  RenderService(std::unique_ptr<Context> context, const ContextOptions& options,
                const RendererOptions& renderer);
  /// Draws a scene with `backend` ("" or "reference") into outputs_[slot] and returns its
  /// image (valid until the next draw into that slot); fills the result's stats, backend,
  /// profile and warnings, not its PNG.
  /// `output` chooses the target: float colour for exr and tiff (unclamped for exr), and
  /// the depth read back when it asks for it.
  Result<const Image*> draw(const Scene& scene, const std::string& backend,
                            const OutputOptions& output, RenderResult& result, int slot);
  /// What render() and draw_only() share: the request's scene (as "accuracy" plans it) drawn
  /// into outputs_[0], the warnings and the size in the result.
  Result<const Image*> draw_request(const Request& request, RenderResult& result);
  /// The renderer for a scene's profile, made current; creates the compatibility one lazily.
  Result<Renderer*> renderer_for(const Scene& scene, std::string& profile);
  Status encode(const Image& image, const OutputOptions& output, RenderResult& result);
  /// Encodes outputs_[slot]'s float image (and depth) as output.format asks (exr, tiff),
  /// through the OpenImageIO module, loaded on first need.
  Status encode_float(int slot, const OutputOptions& output, RenderResult& result);
  /// The OpenImageIO module, loaded for the first request that needs it; unsupported_format
  /// at `path` when it cannot be.
  Result<const ImageCodec*> codec(ImageFormat format, const std::string& path);
  /// "reference": {"image": ...}: decodes the stored reference and compares the candidate
  /// (outputs_[0]) with it, in float when both are float, else in 8-bit levels.
  Result<CompareResult> compare_with_file(const CompareSpec& spec, const OutputOptions& output,
                                          CompareOutcome& out, Image& reference);
  /// For a request with "accuracy": sets `planned` to its scene with the fields left free
  /// chosen by the model, and the plan into the result; leaves `planned` empty without
  /// "accuracy" or for the reference backend (a warning then says it was ignored).
  Status plan(const Request& request, RenderResult& result, std::optional<Scene>& planned);

  ContextOptions options_;
  RendererOptions renderer_options_;
  std::unique_ptr<Context> context_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<Context> compat_context_;  ///< created on first need
  std::unique_ptr<Renderer> compat_renderer_;
  Context* current_ = nullptr;               ///< the context made current last
  PngEncoder encoder_;                       ///< keeps its buffers warm between requests
  std::shared_ptr<const ImageCodec> codec_;  ///< null until a request needs OpenImageIO
  bool parallel_encode_ = true;
  /// The images of the last render (slot 0) and of a compare's reference (slot 1), kept so
  /// that the next request of the same size renders into memory already faulted in.
  RenderOutput outputs_[2];
};

}  // namespace shadepipe::server
