// The interface every context backend implements, and their factories. Each factory returns
// a typed error (backend_unavailable, naming the backend and the EGL/OSMesa cause) instead of
// aborting, so `auto` can fall through to the next backend.
#pragma once

#include <memory>
#include <vector>

#include <shadepipe/context.hpp>

#include "gl/gl_api.hpp"

namespace shadepipe::detail {

class ContextBackend {
 public:
  virtual ~ContextBackend() = default;
  virtual Backend kind() const = 0;
  /// Makes the context current on this thread; "" on success, else the cause.
  virtual std::string make_current() = 0;
  virtual gl::Api::ProcLoader loader() const = 0;
};

Result<std::unique_ptr<ContextBackend>> create_egl_device(int device, GlProfile profile);
Result<std::unique_ptr<ContextBackend>> create_egl_surfaceless(GlProfile profile);
Result<std::unique_ptr<ContextBackend>> create_osmesa(GlProfile profile);
Result<std::vector<DeviceInfo>> list_egl_devices();

}  // namespace shadepipe::detail
