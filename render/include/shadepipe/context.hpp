// Headless OpenGL contexts. One interface, three backends chosen at run time:
//   egl-device      EGL_EXT_device_enumeration + EGL_EXT_platform_device (a GPU, or Mesa's
//                   software device)
//   egl-surfaceless EGL_MESA_platform_surfaceless (Mesa llvmpipe without any display)
//   osmesa          Mesa's off-screen library, when it was found at build time
// None of them needs an X server or DISPLAY. Creation never aborts: every failure is an
// Error (code backend_unavailable) naming the backend and the EGL/OSMesa error.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>

namespace shadepipe {

enum class Backend { automatic, egl_device, egl_surfaceless, osmesa };

/// "auto", "egl-device", "egl-surfaceless", "osmesa".
std::string_view to_string(Backend backend);
/// Parses the spellings above; nullopt-like failure as an Error naming the choices.
Result<Backend> parse_backend(std::string_view name);

/// Whether the osmesa backend was compiled in.
bool osmesa_compiled();

/// GL profile of the context.
enum class GlProfile { core, compatibility };

struct ContextOptions {
  Backend backend = Backend::automatic;  ///< automatic tries egl-device, egl-surfaceless, osmesa
  int device = 0;                        ///< egl-device: index into eglQueryDevicesEXT
  GlProfile profile = GlProfile::core;
};

/// An EGL device as enumerated, for `--list-devices` and diagnostics.
struct DeviceInfo {
  int index = 0;
  std::string extensions;  ///< the device's extension string
  bool software = false;   ///< EGL_MESA_device_software
  std::string drm_path;    ///< EGL_DRM_DEVICE_FILE_EXT where known
};

/// Lists EGL devices; fails when EGL has no device enumeration.
Result<std::vector<DeviceInfo>> list_devices();

/// A current, headless GL context (>= 3.3) owned by this object. Not thread-safe: use one
/// Context per thread (or process). Move-only.
class Context {
 public:
  /// Creates and makes current a context of the requested backend. With Backend::automatic
  /// the backends are tried in order and the error lists why each failed.
  static Result<std::unique_ptr<Context>> create(const ContextOptions& options = {});

  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  /// The backend that actually serves (never automatic).
  Backend backend() const;
  GlProfile profile() const;
  std::string gl_vendor() const;
  std::string gl_renderer() const;
  std::string gl_version() const;
  std::string glsl_version() const;
  /// GL_MAX_SAMPLES of the context.
  int max_samples() const;
  /// GL_MAX_RENDERBUFFER_SIZE / GL_MAX_VIEWPORT_DIMS, the largest image side it can render.
  int max_image_size() const;
  /// Makes this context current on the calling thread again.
  Status make_current();

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  explicit Context(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace shadepipe
