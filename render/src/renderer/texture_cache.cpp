// The texture cache (texture_cache.hpp): content hashing, uploads with the scene's sampler
// state, the trim between renders, and the default textures of every sampler type.
#include "renderer/texture_cache.hpp"

#include <algorithm>
#include <array>
#include <cstring>

#include <shadepipe/json/json_text.hpp>

#include "renderer/draw_errors.hpp"
#include "stopwatch.hpp"

namespace shadepipe::detail {

namespace {

/// Bounds on what the cache keeps between renders: textures, and bytes of texels (a mipmap
/// chain counts 4/3 of its base level).
constexpr std::size_t kMaxCachedTextures = 64;
constexpr std::size_t kMaxCachedTextureBytes = std::size_t{256} << 20;

/// A 64-bit hash of the image's size and bytes, eight bytes at a time.
std::uint64_t image_hash(const Image& image) {
  std::uint64_t h = 0x9e3779b97f4a7c15ull ^ (std::uint64_t(std::uint32_t(image.width)) << 32) ^
                    std::uint64_t(std::uint32_t(image.height));
  const auto mix = [&h](std::uint64_t w) {
    h ^= w;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 32;
  };
  const std::uint8_t* p = image.rgba.data();
  const std::size_t n = image.rgba.size();
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + i, 8);
    mix(w);
  }
  std::uint64_t tail = 0;
  std::memcpy(&tail, p + i, n - i);
  mix(tail ^ (std::uint64_t(n - i) << 56));
  mix(n);
  return h;
}

GLint wrap_mode(TextureWrap w) {
  switch (w) {
    case TextureWrap::repeat:
      return GL_REPEAT;
    case TextureWrap::mirrored_repeat:
      return GL_MIRRORED_REPEAT;
    case TextureWrap::clamp_to_edge:
      return GL_CLAMP_TO_EDGE;
  }
  return GL_REPEAT;
}

GLint min_filter(const Texture& t) {
  if (t.mipmaps)
    return t.min_filter == TextureFilter::nearest ? GL_NEAREST_MIPMAP_LINEAR
                                                  : GL_LINEAR_MIPMAP_LINEAR;
  return t.min_filter == TextureFilter::nearest ? GL_NEAREST : GL_LINEAR;
}

}  // namespace

TextureCache::TextureCache(const gl::Api& gl) : gl_(gl) {
  gl_.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size_);
}

void TextureCache::begin_render() {
  ++render_;
  while (!textures_.empty() &&
         (textures_.size() > kMaxCachedTextures || bytes_ > kMaxCachedTextureBytes)) {
    auto oldest = std::min_element(
        textures_.begin(), textures_.end(),
        [](const auto& a, const auto& b) { return a.second.last_render < b.second.last_render; });
    bytes_ -= oldest->second.bytes;
    textures_.erase(oldest);
  }
}

Result<CachedTexture> TextureCache::get(const std::string& name, const Texture& texture,
                                        RenderStats& stats) {
  const Image& image = *texture.image;
  const Key key{image_hash(image),
                image.width,
                image.height,
                wrap_mode(texture.wrap_s),
                wrap_mode(texture.wrap_t),
                texture.mag_filter == TextureFilter::nearest ? GL_NEAREST : GL_LINEAR,
                min_filter(texture),
                texture.mipmaps};
  if (auto it = textures_.find(key); it != textures_.end()) {
    it->second.last_render = render_;
    return CachedTexture{it->second.texture.get(), it->second.opaque};
  }
  const std::string path = pointer_append("/textures", name);
  if (image.width > max_size_ || image.height > max_size_)
    return make_error(ErrorCode::limit_exceeded,
                      "texture \"" + name + "\" is " + std::to_string(image.width) + "x" +
                          std::to_string(image.height) + ", larger than this context's " +
                          std::to_string(max_size_) + " texels per side (GL_MAX_TEXTURE_SIZE)",
                      path);
  const Stopwatch t0;
  Entry entry;
  entry.texture = gl::Texture::create(gl_);
  gl_.ActiveTexture(GL_TEXTURE0);
  gl_.BindTexture(GL_TEXTURE_2D, entry.texture.get());
  gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 4);  // rows of RGBA8 are whole words
  gl_.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA,
                 GL_UNSIGNED_BYTE, image.rgba.data());
  gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, std::get<3>(key));
  gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, std::get<4>(key));
  gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, std::get<5>(key));
  gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, std::get<6>(key));
  if (texture.mipmaps) gl_.GenerateMipmap(GL_TEXTURE_2D);
  gl_.BindTexture(GL_TEXTURE_2D, 0);
  if (std::vector<GLenum> e = gl::take_errors(gl_); !e.empty())
    return gl_stage_error(e, GlStage::upload, {path, "texture \"" + name + "\""});
  entry.bytes = image.rgba.size() + (texture.mipmaps ? image.rgba.size() / 3 : 0);
  entry.opaque = image.opaque();
  entry.last_render = render_;
  bytes_ += entry.bytes;
  stats.upload_ms += t0.ms();
  const CachedTexture out{entry.texture.get(), entry.opaque};
  textures_.emplace(key, std::move(entry));
  return out;
}

Result<GLuint> TextureCache::fallback(const SamplerType& type) {
  const auto key = std::make_pair(type.target, type.kind);
  if (auto it = defaults_.find(key); it != defaults_.end()) return it->second.first.get();
  // One texel of the kind: white floats, integer zeros, depth 1.
  GLint internal = GL_RGBA8;
  GLenum format = GL_RGBA, data_type = GL_UNSIGNED_BYTE;
  static constexpr std::array<std::uint8_t, 4> kWhite{255, 255, 255, 255};
  static constexpr std::array<std::uint8_t, 4> kZero{0, 0, 0, 0};
  static constexpr float kDepth[6] = {1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f};
  const void* texel = kWhite.data();
  switch (type.kind) {
    case TexelKind::floating:
      break;
    case TexelKind::signed_integer:
      internal = GL_RGBA8I;
      format = GL_RGBA_INTEGER;
      data_type = GL_BYTE;
      texel = kZero.data();
      break;
    case TexelKind::unsigned_integer:
      internal = GL_RGBA8UI;
      format = GL_RGBA_INTEGER;
      texel = kZero.data();
      break;
    case TexelKind::shadow:
      internal = GL_DEPTH_COMPONENT32F;
      format = GL_DEPTH_COMPONENT;
      data_type = GL_FLOAT;
      texel = kDepth;
      break;
  }
  // Six texels for a cube map array's one layer of six faces.
  std::array<std::uint8_t, 24> texels{};
  if (type.kind != TexelKind::shadow)
    for (std::size_t i = 0; i < texels.size(); ++i)
      texels[i] = static_cast<const std::uint8_t*>(texel)[i % 4];
  const void* six = type.kind == TexelKind::shadow ? static_cast<const void*>(kDepth)
                                                   : static_cast<const void*>(texels.data());

  gl::Texture texture = gl::Texture::create(gl_);
  gl::Buffer buffer;
  const GLenum target = type.target;
  gl_.ActiveTexture(GL_TEXTURE0);
  gl_.BindTexture(target, texture.get());
  switch (target) {
    case GL_TEXTURE_1D:
      gl_.TexImage1D(target, 0, internal, 1, 0, format, data_type, texel);
      break;
    case GL_TEXTURE_2D:
    case GL_TEXTURE_RECTANGLE:
    case GL_TEXTURE_1D_ARRAY:
      gl_.TexImage2D(target, 0, internal, 1, 1, 0, format, data_type, texel);
      break;
    case GL_TEXTURE_CUBE_MAP:
      for (GLenum face = 0; face < 6; ++face)
        gl_.TexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + face, 0, internal, 1, 1, 0, format,
                       data_type, texel);
      break;
    case GL_TEXTURE_3D:
    case GL_TEXTURE_2D_ARRAY:
      gl_.TexImage3D(target, 0, internal, 1, 1, 1, 0, format, data_type, texel);
      break;
    case GL_TEXTURE_CUBE_MAP_ARRAY:
      gl_.TexImage3D(target, 0, internal, 1, 1, 6, 0, format, data_type, six);
      break;
    case GL_TEXTURE_BUFFER:
      buffer = gl::Buffer::create(gl_);
      gl_.BindBuffer(GL_TEXTURE_BUFFER, buffer.get());
      gl_.BufferData(GL_TEXTURE_BUFFER, 4, texel, GL_STATIC_DRAW);
      gl_.BindBuffer(GL_TEXTURE_BUFFER, 0);
      gl_.TexBuffer(GL_TEXTURE_BUFFER, static_cast<GLenum>(internal), buffer.get());
      break;
    case GL_TEXTURE_2D_MULTISAMPLE:
    case GL_TEXTURE_2D_MULTISAMPLE_ARRAY: {
      // Multisampled texels cannot be uploaded: the one-sample texture is cleared through a
      // framebuffer instead, and the framebuffers bound before are bound again.
      if (target == GL_TEXTURE_2D_MULTISAMPLE)
        gl_.TexImage2DMultisample(target, 1, static_cast<GLenum>(internal), 1, 1, GL_TRUE);
      else
        gl_.TexImage3DMultisample(target, 1, static_cast<GLenum>(internal), 1, 1, 1, GL_TRUE);
      GLint draw = 0, read = 0;
      gl_.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
      gl_.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
      gl::Framebuffer fbo = gl::Framebuffer::create(gl_);
      gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo.get());
      gl_.FramebufferTexture(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, texture.get(), 0);
      if (type.kind == TexelKind::floating) {
        const GLfloat white[4] = {1.0f, 1.0f, 1.0f, 1.0f};
        gl_.ClearBufferfv(GL_COLOR, 0, white);
      } else if (type.kind == TexelKind::signed_integer) {
        const GLint zero[4] = {0, 0, 0, 0};
        gl_.ClearBufferiv(GL_COLOR, 0, zero);
      } else {
        const GLuint zero[4] = {0, 0, 0, 0};
        gl_.ClearBufferuiv(GL_COLOR, 0, zero);
      }
      gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(draw));
      gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read));
      break;
    }
    default:
      break;
  }
  const bool filtered = target != GL_TEXTURE_BUFFER && target != GL_TEXTURE_2D_MULTISAMPLE &&
                        target != GL_TEXTURE_2D_MULTISAMPLE_ARRAY;
  if (filtered) {
    // Nearest without mipmaps: complete with its one level for every kind (integer
    // textures allow no linear filtering, rectangles no mipmaps and no repeat).
    gl_.TexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl_.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl_.TexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl_.TexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl_.TexParameteri(target, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    if (type.kind == TexelKind::shadow) {
      gl_.TexParameteri(target, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
      gl_.TexParameteri(target, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    }
  }
  gl_.BindTexture(target, 0);
  if (std::vector<GLenum> e = gl::take_errors(gl_); !e.empty())
    return gl_stage_error(e, GlStage::upload,
                          {"", "the default texture of " + std::string(type.name) + " samplers"});
  const GLuint name = texture.get();
  defaults_.emplace(key, std::make_pair(std::move(texture), std::move(buffer)));
  return name;
}

}  // namespace shadepipe::detail
