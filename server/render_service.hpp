// What a render worker does with a parsed request: render it on its warm context (or with
// the float64 reference renderer when the request asks) and encode the PNG. Shared by the
// one-shot `render` command and the service's workers.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <shadepipe/context.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/renderer.hpp>

#include "request.hpp"

namespace shadepipe::server {

struct RenderResult {
  std::vector<std::uint8_t> png;
  int width = 0, height = 0;
  RenderStats stats;
  double encode_ms = 0;
  std::string backend;  ///< the backend that served, or "reference"
};

class RenderService {
 public:
  /// Creates the GL context now (so start-up failures surface at once), unless
  /// `with_context` is false: then only "backend": "reference" requests can be served.
  static Result<std::unique_ptr<RenderService>> create(const ContextOptions& options,
                                                       bool with_context = true);

  Result<RenderResult> render(const Request& request);
  /// The GL context, or nullptr when created without one.
  Context* context() { return context_.get(); }

 private:
  explicit RenderService(std::unique_ptr<Context> context);
  std::unique_ptr<Context> context_;
  std::unique_ptr<Renderer> renderer_;
  PngEncoder encoder_;  ///< keeps its buffers warm between requests
};

}  // namespace shadepipe::server
