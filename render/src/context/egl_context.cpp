// EGL backends: a device display (EGL_EXT_platform_device) and Mesa's surfaceless platform.
// Both render only into framebuffer objects, so the context is made current without a
// surface (EGL_KHR_surfaceless_context) or, where that is missing, with a 1x1 pbuffer.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <string>
#include <utility>

#include "context/backend.hpp"

#ifndef EGL_PLATFORM_SURFACELESS_MESA
#define EGL_PLATFORM_SURFACELESS_MESA 0x31DD
#endif

namespace shadepipe::detail {
namespace {

std::string egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE:
      return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP:
      return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW:
      return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST:
      return "EGL_CONTEXT_LOST";
    default:
      return "EGL error 0x" + std::to_string(e);
  }
}

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool starts = p == list || p[-1] == ' ';
    const bool ends = p[n] == '\0' || p[n] == ' ';
    if (starts && ends) return true;
  }
  return false;
}

void* egl_loader(const char* name) {
  return reinterpret_cast<void*>(eglGetProcAddress(name));
}

Error unavailable(Backend b, const std::string& what) {
  return make_error(ErrorCode::backend_unavailable, std::string(to_string(b)) + ": " + what);
}

template <class Fn>
Fn load_egl(const char* name) {
  return reinterpret_cast<Fn>(eglGetProcAddress(name));
}

/// Owns an initialised display, a context and (only when needed) a pbuffer.
class EglContext final : public ContextBackend {
 public:
  EglContext(Backend kind, EGLDisplay display) : kind_(kind), display_(display) {}
  ~EglContext() override {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  Backend kind() const override { return kind_; }
  gl::Api::ProcLoader loader() const override { return &egl_loader; }
  std::string make_current() override {
    if (eglMakeCurrent(display_, surface_, surface_, context_) != EGL_TRUE)
      return "eglMakeCurrent failed: " + egl_error_name(eglGetError());
    return {};
  }

  /// Initialises the display and creates a >= 3.3 context of the profile.
  Status init(GlProfile profile) {
    EGLint major = 0, minor = 0;
    if (eglInitialize(display_, &major, &minor) != EGL_TRUE)
      return unavailable(kind_, "eglInitialize failed: " + egl_error_name(eglGetError()));
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE)
      return unavailable(kind_,
                         "eglBindAPI(EGL_OPENGL_API) failed: " + egl_error_name(eglGetError()));
    const char* exts = eglQueryString(display_, EGL_EXTENSIONS);
    const bool surfaceless = has_extension(exts, "EGL_KHR_surfaceless_context");

    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                     surfaceless ? 0 : EGL_PBUFFER_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (eglChooseConfig(display_, config_attribs, &config, 1, &count) != EGL_TRUE || count < 1)
      return unavailable(
          kind_, "no EGL config supports desktop OpenGL (" + egl_error_name(eglGetError()) + ")");

    const EGLint mask = profile == GlProfile::core ? EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT
                                                   : EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT;
    static constexpr std::pair<int, int> kVersions[] = {{4, 6}, {4, 5}, {4, 3}, {4, 1}, {3, 3}};
    EGLint last_error = EGL_SUCCESS;
    for (auto [vmaj, vmin] : kVersions) {
      const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    vmaj,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    vmin,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    mask,
                                    EGL_NONE};
      context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, ctx_attribs);
      if (context_ != EGL_NO_CONTEXT) break;
      last_error = eglGetError();
    }
    if (context_ == EGL_NO_CONTEXT)
      return unavailable(kind_, "eglCreateContext found no OpenGL >= 3.3 context (" +
                                    egl_error_name(last_error) + ")");
    if (!surfaceless) {
      const EGLint pb_attribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
      surface_ = eglCreatePbufferSurface(display_, config, pb_attribs);
      if (surface_ == EGL_NO_SURFACE)
        return unavailable(kind_,
                           "eglCreatePbufferSurface failed: " + egl_error_name(eglGetError()));
    }
    if (std::string e = make_current(); !e.empty()) return unavailable(kind_, e);
    return Ok{};
  }

 private:
  Backend kind_;
  EGLDisplay display_;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLSurface surface_ = EGL_NO_SURFACE;
};

Result<std::unique_ptr<ContextBackend>> finish(Backend kind, EGLDisplay display,
                                               GlProfile profile) {
  auto ctx = std::make_unique<EglContext>(kind, display);
  if (auto s = ctx->init(profile); !s) return s.error();
  return std::unique_ptr<ContextBackend>(std::move(ctx));
}

struct DeviceApi {
  PFNEGLQUERYDEVICESEXTPROC query_devices = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC query_device_string = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;
};

Result<DeviceApi> device_api() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client == nullptr)
    return unavailable(Backend::egl_device,
                       "EGL has no client extensions (no EGL vendor library found?): " +
                           egl_error_name(eglGetError()));
  for (const char* ext : {"EGL_EXT_device_enumeration", "EGL_EXT_platform_device"}) {
    const bool via_base = std::strcmp(ext, "EGL_EXT_device_enumeration") == 0 &&
                          has_extension(client, "EGL_EXT_device_base");
    if (!has_extension(client, ext) && !via_base)
      return unavailable(Backend::egl_device, std::string("EGL lacks ") + ext);
  }
  DeviceApi api;
  api.query_devices = load_egl<PFNEGLQUERYDEVICESEXTPROC>("eglQueryDevicesEXT");
  api.query_device_string = load_egl<PFNEGLQUERYDEVICESTRINGEXTPROC>("eglQueryDeviceStringEXT");
  api.get_platform_display = load_egl<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
  if (!api.query_devices || !api.query_device_string || !api.get_platform_display)
    return unavailable(Backend::egl_device, "EGL device entry points are missing");
  return api;
}

Result<std::vector<EGLDeviceEXT>> enumerate(const DeviceApi& api) {
  EGLint count = 0;
  if (api.query_devices(0, nullptr, &count) != EGL_TRUE)
    return unavailable(Backend::egl_device,
                       "eglQueryDevicesEXT failed: " + egl_error_name(eglGetError()));
  std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
  if (count > 0 && api.query_devices(count, devices.data(), &count) != EGL_TRUE)
    return unavailable(Backend::egl_device,
                       "eglQueryDevicesEXT failed: " + egl_error_name(eglGetError()));
  devices.resize(static_cast<std::size_t>(count));
  return devices;
}

}  // namespace

Result<std::vector<DeviceInfo>> list_egl_devices() {
  auto api = device_api();
  if (!api) return api.error();
  auto devices = enumerate(*api);
  if (!devices) return devices.error();
  std::vector<DeviceInfo> out;
  for (std::size_t i = 0; i < devices->size(); ++i) {
    DeviceInfo info;
    info.index = static_cast<int>(i);
    const char* ext = api->query_device_string((*devices)[i], EGL_EXTENSIONS);
    info.extensions = ext ? ext : "";
    info.software = has_extension(ext, "EGL_MESA_device_software");
    if (has_extension(ext, "EGL_EXT_device_drm")) {
      const char* drm = api->query_device_string((*devices)[i], EGL_DRM_DEVICE_FILE_EXT);
      info.drm_path = drm ? drm : "";
    }
    out.push_back(std::move(info));
  }
  return out;
}

Result<std::unique_ptr<ContextBackend>> create_egl_device(int device, GlProfile profile) {
  auto api = device_api();
  if (!api) return api.error();
  auto devices = enumerate(*api);
  if (!devices) return devices.error();
  if (devices->empty()) return unavailable(Backend::egl_device, "EGL enumerates no devices");
  if (device < 0 || static_cast<std::size_t>(device) >= devices->size())
    return unavailable(Backend::egl_device,
                       "device " + std::to_string(device) + " does not exist: EGL enumerates " +
                           std::to_string(devices->size()) + " device(s), 0.." +
                           std::to_string(devices->size() - 1));
  EGLDisplay display = api->get_platform_display(
      EGL_PLATFORM_DEVICE_EXT, (*devices)[static_cast<std::size_t>(device)], nullptr);
  if (display == EGL_NO_DISPLAY)
    return unavailable(Backend::egl_device, "eglGetPlatformDisplayEXT(device " +
                                                std::to_string(device) +
                                                ") failed: " + egl_error_name(eglGetError()));
  return finish(Backend::egl_device, display, profile);
}

Result<std::unique_ptr<ContextBackend>> create_egl_surfaceless(GlProfile profile) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client == nullptr)
    return unavailable(Backend::egl_surfaceless,
                       "EGL has no client extensions (no EGL vendor library found?): " +
                           egl_error_name(eglGetError()));
  if (!has_extension(client, "EGL_MESA_platform_surfaceless"))
    return unavailable(Backend::egl_surfaceless, "EGL lacks EGL_MESA_platform_surfaceless");
  auto get_platform_display = load_egl<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
  if (get_platform_display == nullptr)
    return unavailable(Backend::egl_surfaceless, "eglGetPlatformDisplayEXT is missing");
  EGLDisplay display =
      get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY)
    return unavailable(Backend::egl_surfaceless, "eglGetPlatformDisplayEXT(surfaceless) failed: " +
                                                     egl_error_name(eglGetError()));
  return finish(Backend::egl_surfaceless, display, profile);
}

}  // namespace shadepipe::detail
