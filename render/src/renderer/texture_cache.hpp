// Textures on the GPU. A scene's textures (Scene::textures) come with every request, often
// the same image again (a course's checkerboard, a model's base colour), so each is
// uploaded once per image content and sampler state (wrap, filters, mipmaps) and kept
// between renders; the cache is bounded by count and bytes, trimmed least recently used
// first, and only between renders, so a texture bound for one draw of a frame is never
// deleted before the frame ends. Beside them, the defaults that samplers without a texture
// read (program/samplers.hpp): one 1x1 texture per target and texel kind, made on first use
// and kept.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include "gl/gl_api.hpp"
#include "gl/handles.hpp"
#include "program/samplers.hpp"

namespace shadepipe::detail {

/// A texture in the cache.
struct CachedTexture {
  GLuint name = 0;
  bool opaque = true;  ///< every texel's alpha is 255
};

class TextureCache {
 public:
  /// Reads the context's GL_MAX_TEXTURE_SIZE.
  explicit TextureCache(const gl::Api& gl);

  /// Starts a render: trims the cache to its bounds (nothing is deleted during a render).
  void begin_render();

  /// The texture object of `texture` (a 2D texture, top row of the image first, so that
  /// texture coordinate (0, 0) is its first texel), uploaded on a miss (adding to
  /// stats.upload_ms). Fails with limit_exceeded at /textures/NAME for an image larger than
  /// GL_MAX_TEXTURE_SIZE, with gl_error naming the texture when the upload raises GL
  /// errors. Leaves texture unit 0 active.
  Result<CachedTexture> get(const std::string& name, const Texture& texture, RenderStats& stats);

  /// The default texture a sampler of `type` reads when it has none (default_texture_text):
  /// 1x1 (6 faces for cube maps), nearest filtering, clamped. Fails with gl_error when
  /// making it raises GL errors. Leaves texture unit 0 active and the framebuffer bindings
  /// as they were.
  Result<GLuint> fallback(const SamplerType& type);

  std::size_t size() const { return textures_.size(); }

 private:
  /// Content hash, size, then the sampler state: wrap s, wrap t, mag, min, mipmaps.
  using Key = std::tuple<std::uint64_t, int, int, int, int, int, int, bool>;
  struct Entry {
    gl::Texture texture;
    bool opaque = true;
    std::size_t bytes = 0;
    std::uint64_t last_render = 0;
  };

  const gl::Api& gl_;
  GLint max_size_ = 0;
  std::uint64_t render_ = 0;
  std::size_t bytes_ = 0;
  std::map<Key, Entry> textures_;
  /// By target and texel kind; a buffer texture keeps its buffer.
  std::map<std::pair<GLenum, TexelKind>, std::pair<gl::Texture, gl::Buffer>> defaults_;
};

}  // namespace shadepipe::detail
