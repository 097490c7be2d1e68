// OSMesa backend: Mesa's off-screen library (gone from Mesa 25.1 on, so it is only compiled
// when found). The context needs a client-memory colour buffer to be made current; a 1x1
// one suffices because rendering goes to framebuffer objects.
//
// libOSMesa is loaded with dlopen() the first time an osmesa context is created, not linked:
// it is a whole second Mesa and pulls in libLLVM, whose relocations alone cost a process
// tens of MiB of resident memory and tens of milliseconds at start-up. Linked, every
// shadepipe process paid that, including the service's supervisor, which never touches GL.
// The library stays loaded once opened (unloading Mesa mid-process is not safe).
//
// glcorearb.h (through backend.hpp) must come before osmesa.h, whose gl.h would otherwise
// claim the GL 1.x guards and hide the typedefs the function table needs.
#include "context/backend.hpp"

#include <GL/osmesa.h>
#include <dlfcn.h>

#include <array>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>

namespace shadepipe::detail {
namespace {

/// The entry points of a loaded libOSMesa.
struct OsMesaLibrary {
  decltype(&OSMesaCreateContextAttribs) create_context_attribs = nullptr;
  decltype(&OSMesaMakeCurrent) make_current = nullptr;
  decltype(&OSMesaDestroyContext) destroy_context = nullptr;
  decltype(&OSMesaGetProcAddress) get_proc_address = nullptr;

  /// Opens the library (dlopen keeps one copy per process however often it is called).
  static Result<std::shared_ptr<const OsMesaLibrary>> open() {
    void* handle = nullptr;
    std::string why;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so"}) {
      handle = ::dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (handle != nullptr) break;
      const char* e = ::dlerror();
      why += (why.empty() ? "" : "; ") + std::string(e != nullptr ? e : name);
    }
    if (handle == nullptr)
      return make_error(ErrorCode::backend_unavailable,
                        "osmesa: libOSMesa cannot be loaded (" + why +
                            "); install libosmesa6 or choose an EGL backend");
    auto lib = std::make_shared<OsMesaLibrary>();
    auto sym = [&](auto& fn, const char* name) {
      fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(::dlsym(handle, name));
      return fn != nullptr;
    };
    if (!sym(lib->create_context_attribs, "OSMesaCreateContextAttribs") ||
        !sym(lib->make_current, "OSMesaMakeCurrent") ||
        !sym(lib->destroy_context, "OSMesaDestroyContext") ||
        !sym(lib->get_proc_address, "OSMesaGetProcAddress"))
      return make_error(ErrorCode::backend_unavailable,
                        "osmesa: libOSMesa lacks OSMesaCreateContextAttribs (Mesa older than "
                        "11.2?)");
    return std::shared_ptr<const OsMesaLibrary>(std::move(lib));
  }
};

class OsMesaContext final : public ContextBackend {
 public:
  OsMesaContext(std::shared_ptr<const OsMesaLibrary> lib, OSMesaContext ctx)
      : lib_(std::move(lib)), ctx_(ctx) {}
  ~OsMesaContext() override { lib_->destroy_context(ctx_); }
  OsMesaContext(const OsMesaContext&) = delete;
  OsMesaContext& operator=(const OsMesaContext&) = delete;

  Backend kind() const override { return Backend::osmesa; }
  gl::Api::ProcLoader loader() const override {
    return [lib = lib_](const char* name) {
      return reinterpret_cast<void*>(lib->get_proc_address(name));
    };
  }
  std::string make_current() override {
    if (lib_->make_current(ctx_, pixel_.data(), GL_UNSIGNED_BYTE, 1, 1) != GL_TRUE)
      return "OSMesaMakeCurrent failed";
    return {};
  }

 private:
  std::shared_ptr<const OsMesaLibrary> lib_;
  OSMesaContext ctx_;
  std::array<unsigned char, 4> pixel_{};
};

}  // namespace

Result<std::unique_ptr<ContextBackend>> create_osmesa(GlProfile profile) {
  auto lib = OsMesaLibrary::open();
  if (!lib) return lib.error();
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
    OSMesaContext ctx = lib.value()->create_context_attribs(attribs, nullptr);
    if (ctx == nullptr) continue;
    auto backend = std::make_unique<OsMesaContext>(lib.value(), ctx);
    if (std::string e = backend->make_current(); !e.empty())
      return make_error(ErrorCode::backend_unavailable, "osmesa: " + e);
    return std::unique_ptr<ContextBackend>(std::move(backend));
  }
  return make_error(ErrorCode::backend_unavailable,
                    "osmesa: OSMesaCreateContextAttribs gave no OpenGL >= 3.3 context");
}

}  // namespace shadepipe::detail
