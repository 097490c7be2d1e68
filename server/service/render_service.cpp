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
                                         RenderResult& result, int slot) {
  RenderOutput& out = outputs_[slot];
  if (backend == "reference") {
    if (has_custom_shaders(scene))
      return make_error(ErrorCode::invalid_request,
                        "the float64 reference renderer draws the built-in model only; custom "
                        "\"shaders\" need the GL backend",
                        "/backend");
    const auto t0 = Clock::now();
    auto ref = render_reference(scene);
    if (!ref) return ref.error();
    result.stats.draw_ms = ms_since(t0);
    result.backend = "reference";
    out.image = quantize(ref.value());
    return &out.image;
  }
  auto renderer = renderer_for(scene, result.profile);
  if (!renderer) return renderer.error();
  if (auto s = renderer.value()->render(scene, out); !s) return s.error();
  result.stats = out.stats;
  result.warnings = std::move(out.warnings);
  result.interfaces = std::move(out.interfaces);
  result.backend = std::string(to_string(current_->backend()));
  return &out.image;
}

Status RenderService::encode(const Image& image, const OutputOptions& output,
                             RenderResult& result) {
  const auto t0 = Clock::now();
  PngOptions options = png_options(output);
  options.parallel = parallel_encode_;
  auto png = encoder_.encode(image, options);
  if (!png) return png.error();
  result.encode_ms = ms_since(t0);
  result.png = std::move(png.value());
  return Ok{};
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

Result<RenderResult> RenderService::render(const Request& request) {
  RenderResult result;
  std::optional<Scene> planned;
  if (auto s = plan(request, result, planned); !s) return s.error();
  std::vector<std::string> planning = std::move(result.warnings);
  if (result.accuracy)
    planning.insert(planning.end(), result.accuracy->warnings.begin(),
                    result.accuracy->warnings.end());
  auto image = draw(planned ? *planned : request.scene, request.backend, result, 0);
  if (!image) return image.error();
  result.warnings.insert(result.warnings.begin(), planning.begin(), planning.end());
  result.warnings.insert(result.warnings.begin(), request.warnings.begin(), request.warnings.end());
  if (auto s = encode(*image.value(), request.output, result); !s) return s.error();
  result.width = image.value()->width;
  result.height = image.value()->height;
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
      draw(planned ? *planned : request.scene, request.backend, out.candidate, 0);
  if (!candidate_image) return candidate_image.error();
  out.candidate.warnings.insert(out.candidate.warnings.begin(), planning.begin(), planning.end());
  out.candidate.warnings.insert(out.candidate.warnings.begin(), request.warnings.begin(),
                                request.warnings.end());
  auto reference_image = draw(spec.reference, spec.reference_backend, out.reference, 1);
  if (!reference_image) return as_reference_error(reference_image.error());
  const Image& candidate = *candidate_image.value();
  const Image& reference = *reference_image.value();
  auto metrics = compare_images(candidate, reference, spec.tolerance);
  if (!metrics) {
    Error e = metrics.error();
    e.message = "the candidate and the reference cannot be compared: " + e.message;
    e.path = "/reference";
    return e;
  }
  out.metrics = std::move(metrics.value());
  if (auto s = encode(candidate, request.output, out.candidate); !s) return s.error();
  out.candidate.width = out.reference.width = candidate.width;
  out.candidate.height = out.reference.height = candidate.height;
  if (spec.reference_image)
    if (auto s = encode(reference, request.output, out.reference); !s) return s.error();
  if (spec.heatmap) {
    const Image heat = diff_heatmap(out.metrics, reference, spec.heatmap_scale);
    RenderResult scratch;
    if (auto s = encode(heat, request.output, scratch); !s) return s.error();
    out.heatmap = std::move(scratch.png);
  }
  return out;
}

}  // namespace shadepipe::server
