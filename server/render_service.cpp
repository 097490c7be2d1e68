#include "render_service.hpp"

#include <shadepipe/png.hpp>
#include <shadepipe/reference.hpp>

#include <chrono>

namespace shadepipe::server {

Result<std::unique_ptr<RenderService>> RenderService::create(const ContextOptions& options,
                                                             bool with_context) {
  if (!with_context) return std::unique_ptr<RenderService>(new RenderService(nullptr));
  auto context = Context::create(options);
  if (!context) return context.error();
  return std::unique_ptr<RenderService>(new RenderService(std::move(context.value())));
}

RenderService::RenderService(std::unique_ptr<Context> context)
    : context_(std::move(context)),
      renderer_(context_ ? std::make_unique<Renderer>(*context_) : nullptr) {}

Result<RenderResult> RenderService::render(const Request& request) {
  RenderResult result;
  Image image;
  if (request.backend == "reference") {
    const auto t0 = std::chrono::steady_clock::now();
    auto ref = render_reference(request.scene);
    if (!ref) return ref.error();
    image = quantize(ref.value());
    result.stats.draw_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    result.backend = "reference";
  } else {
    if (!renderer_)
      return make_error(ErrorCode::backend_unavailable,
                        "this service runs without a GL context: only \"backend\": "
                        "\"reference\" requests can be served",
                        "/backend");
    auto out = renderer_->render(request.scene);
    if (!out) return out.error();
    image = std::move(out->image);
    result.stats = out->stats;
    result.backend = std::string(to_string(context_->backend()));
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto png = encoder_.encode(image, png_options(request.output));
  if (!png) return png.error();
  result.encode_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  result.png = std::move(png.value());
  result.width = image.width;
  result.height = image.height;
  return result;
}

}  // namespace shadepipe::server
