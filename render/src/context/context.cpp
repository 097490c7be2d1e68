#include <shadepipe/context.hpp>

#include <algorithm>
#include <string>
#include <utility>

#include "context/backend.hpp"
#include "context/context_impl.hpp"

namespace shadepipe {

std::string_view to_string(Backend backend) {
  switch (backend) {
    case Backend::automatic:
      return "auto";
    case Backend::egl_device:
      return "egl-device";
    case Backend::egl_surfaceless:
      return "egl-surfaceless";
    case Backend::osmesa:
      return "osmesa";
  }
  return "auto";
}

Result<Backend> parse_backend(std::string_view name) {
  for (Backend b :
       {Backend::automatic, Backend::egl_device, Backend::egl_surfaceless, Backend::osmesa})
    if (name == to_string(b)) return b;
  return make_error(ErrorCode::invalid_request,
                    "unknown backend \"" + std::string(name) +
                        "\": choose auto, egl-device, egl-surfaceless or osmesa");
}

bool osmesa_compiled() {
#ifdef SHADEPIPE_HAVE_OSMESA
  return true;
#else
  return false;
#endif
}

Result<std::vector<DeviceInfo>> list_devices() {
  return detail::list_egl_devices();
}

namespace {

Result<std::unique_ptr<detail::ContextBackend>> create_backend(Backend b, const ContextOptions& o) {
  switch (b) {
    case Backend::egl_device:
      return detail::create_egl_device(o.device, o.profile);
    case Backend::egl_surfaceless:
      return detail::create_egl_surfaceless(o.profile);
    case Backend::osmesa:
#ifdef SHADEPIPE_HAVE_OSMESA
      return detail::create_osmesa(o.profile);
#else
      return make_error(ErrorCode::backend_unavailable,
                        "osmesa: this build has no OSMesa backend (libOSMesa was not found "
                        "when shadepipe was built)");
#endif
    case Backend::automatic:
      break;
  }
  return make_error(ErrorCode::internal, "create_backend(auto)");
}

Result<std::string> query_string(const gl::Api& gl, GLenum name) {
  const GLubyte* s = gl.GetString(name);
  if (s == nullptr) return make_error(ErrorCode::gl_error, "glGetString returned NULL");
  return std::string(reinterpret_cast<const char*>(s));
}

}  // namespace

Result<std::unique_ptr<Context>> Context::create(const ContextOptions& options) {
  std::vector<Backend> order;
  if (options.backend == Backend::automatic)
    order = {Backend::egl_device, Backend::egl_surfaceless, Backend::osmesa};
  else
    order = {options.backend};

  std::string failures;
  for (Backend b : order) {
    auto backend = create_backend(b, options);
    if (!backend) {
      failures += (failures.empty() ? "" : "; ") + backend.error().message;
      continue;
    }
    auto impl = std::make_unique<Impl>();
    impl->backend = std::move(backend.value());
    impl->profile = options.profile;
    if (std::string missing = impl->gl.load(impl->backend->loader()); !missing.empty()) {
      failures += (failures.empty() ? "" : "; ") + std::string(to_string(b)) +
                  ": the context lacks " + missing;
      continue;
    }
    auto version = query_string(impl->gl, GL_VERSION);
    if (!version) {
      failures += (failures.empty() ? "" : "; ") + std::string(to_string(b)) +
                  ": glGetString(GL_VERSION) failed";
      continue;
    }
    impl->gl.GetIntegerv(GL_MAX_SAMPLES, &impl->max_samples);
    GLint rb = 0;
    impl->gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &rb);
    GLint vp[2] = {0, 0};
    impl->gl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, vp);
    impl->max_image_size = std::min({rb, vp[0], vp[1]});
    gl::drain_errors(impl->gl);
    return std::unique_ptr<Context>(new Context(std::move(impl)));
  }
  return make_error(ErrorCode::backend_unavailable,
                    options.backend == Backend::automatic
                        ? "no backend could create an OpenGL context: " + failures
                        : failures);
}

Context::Context(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Context::~Context() = default;

Backend Context::backend() const {
  return impl_->backend->kind();
}
GlProfile Context::profile() const {
  return impl_->profile;
}
std::string Context::gl_vendor() const {
  auto s = query_string(impl_->gl, GL_VENDOR);
  return s ? s.value() : std::string();
}
std::string Context::gl_renderer() const {
  auto s = query_string(impl_->gl, GL_RENDERER);
  return s ? s.value() : std::string();
}
std::string Context::gl_version() const {
  auto s = query_string(impl_->gl, GL_VERSION);
  return s ? s.value() : std::string();
}
std::string Context::glsl_version() const {
  auto s = query_string(impl_->gl, GL_SHADING_LANGUAGE_VERSION);
  return s ? s.value() : std::string();
}
int Context::max_samples() const {
  return impl_->max_samples;
}
int Context::max_image_size() const {
  return impl_->max_image_size;
}

Status Context::make_current() {
  if (std::string e = impl_->backend->make_current(); !e.empty())
    return make_error(ErrorCode::backend_unavailable, std::string(to_string(backend())) + ": " + e);
  return Ok{};
}

}  // namespace shadepipe
