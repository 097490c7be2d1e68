#include "render_service.hpp"

#include <shadepipe/png.hpp>

#include <chrono>

namespace shadepipe::server {

Result<std::unique_ptr<RenderService>> RenderService::create(const ContextOptions& options) {
  auto context = Context::create(options);
  if (!context) return context.error();
  return std::unique_ptr<RenderService>(new RenderService(std::move(context.value())));
}

RenderService::RenderService(std::unique_ptr<Context> context)
    : context_(std::move(context)), renderer_(*context_) {}

Result<RenderResult> RenderService::render(const Request& request) {
  RenderResult result;
  Image image;
  if (request.backend == "reference") {
    return make_error(ErrorCode::invalid_request, "the reference backend is not available yet",
                      "/backend");
  }
  auto out = renderer_.render(request.scene);
  if (!out) return out.error();
  image = std::move(out->image);
  result.stats = out->stats;
  result.backend = std::string(to_string(context_->backend()));
  const auto t0 = std::chrono::steady_clock::now();
  auto png = encode_png(image, png_options(request.output));
  if (!png) return png.error();
  result.encode_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  result.png = std::move(png.value());
  result.width = image.width;
  result.height = image.height;
  return result;
}

}  // namespace shadepipe::server
