#include "service/render_service.hpp"

#include <shadepipe/accuracy.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/reference.hpp>

#include <algorithm>
#include <chrono>

namespace shadepipe::server {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool has_custom_shaders(const Scene& scene) {
  if (scene.shaders) return true;
  for (const Object& o : scene.objects)
    if (o.shaders) return true;
  return false;
}

/// Moves a reference-configuration error under "/reference".
Error as_reference_error(Error e) {
  e.message = "the reference configuration: " + e.message;
  e.path = "/reference" + e.path;
  return e;
}

}  // namespace

Result<std::unique_ptr<RenderService>> RenderService::create(const ContextOptions& options,
                                                             bool with_context,
                                                             const RendererOptions& renderer) {
  if (!with_context)
    return std::unique_ptr<RenderService>(new RenderService(nullptr, options, renderer));
  ContextOptions core = options;
  core.profile = GlProfile::core;
  auto context = Context::create(core);
  if (!context) return context.error();
  return std::unique_ptr<RenderService>(
      new RenderService(std::move(context.value()), options, renderer));
}

RenderService::RenderService(std::unique_ptr<Context> context, const ContextOptions& options,
                             const RendererOptions& renderer)
    : options_(options),
      renderer_options_(renderer),
      context_(std::move(context)),
      renderer_(context_ ? std::make_unique<Renderer>(*context_, renderer_options_) : nullptr),
      current_(context_.get()) {}

RenderService::~RenderService() {
  // Each renderer deletes its GL objects on its own context, before any context goes: an
  // EGL context's end terminates the display both share.
  if (compat_renderer_ && compat_context_->make_current().ok()) compat_renderer_.reset();
  if (renderer_ && context_->make_current().ok()) renderer_.reset();
  compat_renderer_.reset();
  renderer_.reset();
  compat_context_.reset();
  context_.reset();
}

Result<Renderer*> RenderService::renderer_for(const Scene& scene, std::string& profile) {
  if (!renderer_)
    return make_error(ErrorCode::backend_unavailable,
                      "this service runs without a GL context: only \"backend\": "
                      "\"reference\" requests can be served",
                      "/backend");
  Context* context = context_.get();
  Renderer* renderer = renderer_.get();
  profile = "core";
  if (required_profile(scene) == GlProfile::compatibility) {
    if (!compat_context_) {
      ContextOptions compat = options_;
      compat.backend = context_->backend();  // the one that serves, never automatic
      compat.profile = GlProfile::compatibility;
      auto created = Context::create(compat);
      current_ = nullptr;  // creation made the new context current, or left none
      if (!created) {
        Error e = created.error();
        e.message =
            "these shaders need a compatibility-profile context (no #version, a "
            "version below 140, or \"compatibility\"), which " +
            std::string(to_string(context_->backend())) + " cannot create: " + e.message;
        e.path = scene.shaders ? scene.shaders->path : "/objects";
        return e;
      }
      compat_context_ = std::move(created.value());
      compat_renderer_ = std::make_unique<Renderer>(*compat_context_, renderer_options_);
      current_ = compat_context_.get();
    }
    context = compat_context_.get();
    renderer = compat_renderer_.get();
    profile = "compatibility";
  }
  if (current_ != context) {
    if (auto s = context->make_current(); !s) return s.error();
    current_ = context;
  }
  return renderer;
}

Status RenderService::prepare(GlProfile profile) {
  if (profile == GlProfile::core || !renderer_) return Ok{};
  // A scene whose only object has shaders without #version needs the compatibility context.
  Scene scene;
  CustomShaders legacy;
  legacy.vertex = legacy.fragment = "void main() {}";
  scene.shaders = legacy;
  std::string name;
  auto renderer = renderer_for(scene, name);
  if (!renderer) return renderer.error();
  return Ok{};
}

Result<const Image*> RenderService::draw(const Scene& scene, const std::string& backend,
                                         const OutputOptions& output, RenderResult& result,
                                         int slot) {
  RenderOutput& out = outputs_[slot];
  const bool float_output = output.format != ImageFormat::png;
  if (backend == "reference") {
    if (has_custom_shaders(scene))
      return make_error(ErrorCode::invalid_request,
                        "the float64 reference renderer draws the built-in model only; custom "
                        "\"shaders\" need the GL backend",
                        "/backend");
    if (output.depth)
      return make_error(ErrorCode::invalid_request,
                        "the float64 reference renderer writes colour only; a depth channel "
                        "needs the GL backend",
                        "/output/depth");
    const auto t0 = Clock::now();
    ReferenceOptions options;
    options.clamp = output.format != ImageFormat::exr;  // EXR holds the unclamped truth
    auto ref = render_reference(scene, options);
    if (!ref) return ref.error();
    result.stats.draw_ms = ms_since(t0);
    result.backend = "reference";
    out.image = quantize(ref.value());
    if (float_output) out.float_image = std::move(ref.value());
    return &out.image;
  }
  auto renderer = renderer_for(scene, result.profile);
  if (!renderer) return renderer.error();
  RenderOptions options;
  options.float_output = float_output;
  options.unclamped = output.format == ImageFormat::exr;
  options.depth = output.depth;
  if (auto s = renderer.value()->render(scene, out, options); !s) return s.error();
  result.stats = out.stats;
  result.warnings = std::move(out.warnings);
  result.interfaces = std::move(out.interfaces);
  result.backend = std::string(to_string(current_->backend()));
  return &out.image;
}

PngOptions RenderService::png_options_for(const OutputOptions& output) const {
  PngOptions options = png_options(output);
  options.parallel = parallel_encode_;
  return options;
}

Status RenderService::encode_png_into(PngEncoder& encoder, const Image& image,
                                      const PngOptions& options, RenderResult& result) {
  const auto t0 = Clock::now();
  auto png = encoder.encode(image, options);
  if (!png) return png.error();
  result.encode_ms = ms_since(t0);
  result.png = std::move(png.value());
  return Ok{};
}

Status RenderService::encode(const Image& image, const OutputOptions& output,
                             RenderResult& result) {
  return encode_png_into(encoder_, image, png_options_for(output), result);
}

Result<const ImageCodec*> RenderService::codec(ImageFormat format, const std::string& path) {
  if (!codec_) {
    auto loaded = ImageCodec::load(format);
    if (!loaded) {
      Error e = loaded.error();
      e.path = path;
      return e;
    }
    codec_ = std::move(loaded.value());
  }
  return codec_.get();
}

Status RenderService::encode_float(int slot, const OutputOptions& output, RenderResult& result) {
  auto c = codec(output.format, "/output/format");
  if (!c) return c.error();
  const auto t0 = Clock::now();
  const RenderOutput& out = outputs_[slot];
  auto bytes = c.value()->encode(out.float_image, output.format, output.exr_float,
                                 output.depth ? &out.depth : nullptr);
  if (!bytes) return bytes.error();
  result.encode_ms = ms_since(t0);
  result.png = std::move(bytes.value());
  result.format = output.format;
  return Ok{};
}

Result<CompareResult> RenderService::compare_with_file(const CompareSpec& spec,
                                                       const OutputOptions& output,
                                                       CompareOutcome& out, Image& reference) {
  const std::vector<std::uint8_t>& bytes = *spec.reference_file;
  const std::string& at = spec.reference_file_path;
  const ImageFormat format = sniff_image_format(bytes).value_or(ImageFormat::png);
  out.reference_file = format;
  out.reference.backend = std::string(to_string(format));
  const RenderOutput& candidate = outputs_[0];
  const auto located = [&](Error e) {
    e.message = "the reference image (" + at + "): " + e.message;
    e.path = at;
    return e;
  };
  if (format == ImageFormat::png) {
    auto decoded = decode_png(bytes);
    if (!decoded) return located(decoded.error());
    reference = std::move(decoded.value());
    auto r = compare_images(candidate.image, reference, spec.tolerance);
    if (!r) return located(r.error());
    return r;
  }
  auto c = codec(format, at);
  if (!c) return c.error();
  // A reference of another size cannot be compared, so the candidate's size is its limit:
  // a header declaring more is refused before any pixel is decoded.
  DecodeLimits limits;
  limits.max_pixels = std::uint64_t(candidate.image.width) * std::uint64_t(candidate.image.height);
  auto decoded = c.value()->decode(bytes, limits);
  if (!decoded) {
    Error e = decoded.error();
    if (e.code == ErrorCode::limit_exceeded)
      e = make_error(ErrorCode::invalid_request, e.message + " (the candidate is " +
                                                     std::to_string(candidate.image.width) + "x" +
                                                     std::to_string(candidate.image.height) +
                                                     "): the images differ in size");
    return located(e);
  }
  const DecodedImage& d = decoded.value();
  FloatImage floats{d.width, d.height, std::vector<double>(d.rgba.begin(), d.rgba.end())};
  reference = quantize(floats);
  const bool reference_float = d.is_float || d.bits > 8;
  auto r = reference_float && output.format != ImageFormat::png
               ? compare_images(candidate.float_image, floats, spec.tolerance)
               : compare_images(candidate.image, reference, spec.tolerance);
  if (!r) return located(r.error());
  return r;
}

Status RenderService::plan(const Request& request, RenderResult& result,
                           std::optional<Scene>& planned) {
  if (!request.accuracy) return Ok{};
  if (request.backend == "reference" || !context_) {
    result.warnings.push_back(
        "/accuracy: the float64 reference renderer is the accuracy budget's measure, so "
        "\"accuracy\" chooses nothing for \"backend\": \"reference\"");
    return Ok{};
  }
  AccuracyRequest wanted = *request.accuracy;
  wanted.max_samples = std::min(wanted.max_samples, context_->max_samples());
  auto chosen = plan_accuracy(request.scene, wanted);
  if (!chosen) return chosen.error();
  planned = request.scene;
  apply_accuracy(*planned, chosen.value());
  result.accuracy = std::move(chosen.value());
  return Ok{};
}

Result<const Image*> RenderService::draw_request(const Request& request, RenderResult& result) {
  std::optional<Scene> planned;
  if (auto s = plan(request, result, planned); !s) return s.error();
  std::vector<std::string> planning = std::move(result.warnings);
  if (result.accuracy)
    planning.insert(planning.end(), result.accuracy->warnings.begin(),
                    result.accuracy->warnings.end());
  auto image = draw(planned ? *planned : request.scene, request.backend, request.output, result, 0);
  if (!image) return image.error();
  result.warnings.insert(result.warnings.begin(), planning.begin(), planning.end());
  result.warnings.insert(result.warnings.begin(), request.warnings.begin(), request.warnings.end());
  result.width = image.value()->width;
  result.height = image.value()->height;
  return image;
}

Result<RenderResult> RenderService::render(const Request& request) {
  RenderResult result;
  auto image = draw_request(request, result);
  if (!image) return image.error();
  if (auto s = request.output.format == ImageFormat::png
                   ? encode(*image.value(), request.output, result)
                   : encode_float(0, request.output, result);
      !s)
    return s.error();
  return result;
}

Result<RenderResult> RenderService::draw_only(const Request& request) {
  if (request.output.format != ImageFormat::png)
    return make_error(ErrorCode::internal, "draw_only() encodes PNG only", "/output/format");
  RenderResult result;
  auto image = draw_request(request, result);
  if (!image) return image.error();
  return result;
}

Result<CompareOutcome> RenderService::compare(const Request& request) {
  if (!request.compare)
    return make_error(ErrorCode::internal, "compare() needs a compare request", "/op");
  const CompareSpec& spec = *request.compare;
  CompareOutcome out;
  std::optional<Scene> planned;
  if (auto s = plan(request, out.candidate, planned); !s) return s.error();
  std::vector<std::string> planning = std::move(out.candidate.warnings);
  if (out.candidate.accuracy)
    planning.insert(planning.end(), out.candidate.accuracy->warnings.begin(),
                    out.candidate.accuracy->warnings.end());
  auto candidate_image =
      draw(planned ? *planned : request.scene, request.backend, request.output, out.candidate, 0);
  if (!candidate_image) return candidate_image.error();
  out.candidate.warnings.insert(out.candidate.warnings.begin(), planning.begin(), planning.end());
  out.candidate.warnings.insert(out.candidate.warnings.begin(), request.warnings.begin(),
                                request.warnings.end());
  const Image& candidate = *candidate_image.value();
  Image stored;  // the decoded reference file, in 8 bits
  Result<CompareResult> metrics = Error{};
  if (spec.reference_file) {
    metrics = compare_with_file(spec, request.output, out, stored);
  } else {
    auto reference_image =
        draw(spec.reference, spec.reference_backend, request.output, out.reference, 1);
    if (!reference_image) return as_reference_error(reference_image.error());
    metrics =
        request.output.format == ImageFormat::png
            ? compare_images(candidate, *reference_image.value(), spec.tolerance)
            : compare_images(outputs_[0].float_image, outputs_[1].float_image, spec.tolerance);
  }
  const Image& reference = spec.reference_file ? stored : outputs_[1].image;
  if (!metrics && spec.reference_file) return metrics.error();
  if (!metrics) {
    Error e = metrics.error();
    e.message = "the candidate and the reference cannot be compared: " + e.message;
    e.path = "/reference";
    return e;
  }
  out.metrics = std::move(metrics.value());
  const bool png = request.output.format == ImageFormat::png;
  if (auto s = png ? encode(candidate, request.output, out.candidate)
                   : encode_float(0, request.output, out.candidate);
      !s)
    return s.error();
  out.candidate.width = out.reference.width = candidate.width;
  out.candidate.height = out.reference.height = candidate.height;
  if (spec.reference_image && spec.reference_file) {
    out.reference.png = *spec.reference_file;  // the stored file, as it came
    out.reference.format = *out.reference_file;
  } else if (spec.reference_image) {
    if (auto s = png ? encode(reference, request.output, out.reference)
                     : encode_float(1, request.output, out.reference);
        !s)
      return s.error();
  }
  if (spec.heatmap) {
    const Image heat = diff_heatmap(out.metrics, reference, spec.heatmap_scale);
    RenderResult scratch;
    if (auto s = encode(heat, request.output, scratch); !s) return s.error();
    out.heatmap = std::move(scratch.png);
  }
  return out;
}

}  // namespace shadepipe::server
