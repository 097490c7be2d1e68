// What a Context holds: the backend and the GL function table loaded through it. Internal:
// the renderer reaches the table through Context::impl().
#pragma once

#include <memory>

#include <shadepipe/context.hpp>

#include "context/backend.hpp"
#include "gl/gl_api.hpp"

namespace shadepipe {

struct Context::Impl {
  std::unique_ptr<detail::ContextBackend> backend;
  gl::Api gl;
  GlProfile profile = GlProfile::core;
  GLint max_samples = 1;
  GLint max_image_size = 0;
};

}  // namespace shadepipe
