// OSMesa backend: Mesa's off-screen library (gone from Mesa 25.1 on, so it is only compiled
// when found). The context needs a client-memory colour buffer to be made current; a 1x1
// one suffices because rendering goes to framebuffer objects.
// glcorearb.h (through backend.hpp) must come before osmesa.h, whose gl.h would otherwise
// claim the GL 1.x guards and hide the typedefs the function table needs.
#include "context/backend.hpp"

#include <GL/osmesa.h>

#include <array>
#include <string>
#include <utility>

namespace shadepipe::detail {
namespace {

void* osmesa_loader(const char* name) {
  return reinterpret_cast<void*>(OSMesaGetProcAddress(name));
}

class OsMesaContext final : public ContextBackend {
 public:
  explicit OsMesaContext(OSMesaContext ctx) : ctx_(ctx) {}
  ~OsMesaContext() override { OSMesaDestroyContext(ctx_); }
  OsMesaContext(const OsMesaContext&) = delete;
  OsMesaContext& operator=(const OsMesaContext&) = delete;

  Backend kind() const override { return Backend::osmesa; }
  gl::Api::ProcLoader loader() const override { return &osmesa_loader; }
  std::string make_current() override {
    if (OSMesaMakeCurrent(ctx_, pixel_.data(), GL_UNSIGNED_BYTE, 1, 1) != GL_TRUE)
      return "OSMesaMakeCurrent failed";
    return {};
  }

 private:
  OSMesaContext ctx_;
  std::array<unsigned char, 4> pixel_{};
};

}  // namespace

Result<std::unique_ptr<ContextBackend>> create_osmesa(GlProfile profile) {
  static constexpr std::pair<int, int> kVersions[] = {{4, 5}, {4, 3}, {4, 1}, {3, 3}};
  for (auto [major, minor] : kVersions) {
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_PROFILE,
                           profile == GlProfile::core ? OSMESA_CORE_PROFILE : OSMESA_COMPAT_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           major,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           minor,
                           0};
    OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (ctx == nullptr) continue;
    auto backend = std::make_unique<OsMesaContext>(ctx);
    if (std::string e = backend->make_current(); !e.empty())
      return make_error(ErrorCode::backend_unavailable, "osmesa: " + e);
    return std::unique_ptr<ContextBackend>(std::move(backend));
  }
  return make_error(ErrorCode::backend_unavailable,
                    "osmesa: OSMesaCreateContextAttribs gave no OpenGL >= 3.3 context");
}

}  // namespace shadepipe::detail
