// The render target (render_target.hpp): its framebuffers, the resolve and the readbacks.
// A framebuffer that comes out incomplete leaves the target empty, so the next render
// creates it again rather than drawing into a half-made one.
#include "renderer/render_target.hpp"

#include <cstring>
#include <limits>
#include <string>

namespace shadepipe::detail {

namespace {

/// GL_PACK_INVERT_MESA (GL_MESA_pack_invert, in glext.h rather than glcorearb.h).
constexpr GLenum kPackInvertMesa = 0x8758;

}  // namespace

RenderTarget::RenderTarget(const gl::Api& gl) : gl_(gl) {
  GLint extensions = 0;
  gl_.GetIntegerv(GL_NUM_EXTENSIONS, &extensions);
  for (GLint i = 0; i < extensions && !pack_invert_; ++i) {
    const GLubyte* name = gl_.GetStringi(GL_EXTENSIONS, static_cast<GLuint>(i));
    pack_invert_ = name != nullptr &&
                   std::strcmp(reinterpret_cast<const char*>(name), "GL_MESA_pack_invert") == 0;
  }
}

Status RenderTarget::ensure(int w, int h, int samples, bool is_float, bool float_samples) {
  float_samples = float_samples && samples > 1 && !is_float;
  if (draw_fbo_ && width_ == w && height_ == h && samples_ == samples && is_float_ == is_float &&
      float_samples_ == float_samples)
    return Ok{};
  const auto clear = [this] {
    draw_fbo_.reset();
    draw_color_.reset();
    draw_depth_.reset();
    resolve_fbo_.reset();
    resolve_color_.reset();
    width_ = height_ = samples_ = 0;
    is_float_ = float_samples_ = false;
  };
  const auto failure = [&](const std::string& what) {
    clear();
    return make_error(ErrorCode::gl_error, what);
  };
  clear();
  const GLenum color_format = is_float || float_samples ? GL_RGBA32F : GL_RGBA8;
  const GLsizei s = samples > 1 ? samples : 0;
  auto storage = [&](gl::Renderbuffer& rb, GLenum format, GLsizei n) {
    rb = gl::Renderbuffer::create(gl_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, rb.get());
    gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, n, format, w, h);
  };
  draw_fbo_ = gl::Framebuffer::create(gl_);
  gl_.BindFramebuffer(GL_FRAMEBUFFER, draw_fbo_.get());
  storage(draw_color_, color_format, s);
  gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                              draw_color_.get());
  storage(draw_depth_, GL_DEPTH_COMPONENT24, s);
  gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                              draw_depth_.get());
  if (GLenum st = gl_.CheckFramebufferStatus(GL_FRAMEBUFFER); st != GL_FRAMEBUFFER_COMPLETE)
    return failure("the " + std::to_string(w) + "x" + std::to_string(h) + " framebuffer" +
                   (samples > 1 ? " with " + std::to_string(samples) + " samples" : "") +
                   " is incomplete (status 0x" + std::to_string(st) + ")");
  if (samples > 1) {
    resolve_fbo_ = gl::Framebuffer::create(gl_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_.get());
    storage(resolve_color_, is_float ? GL_RGBA32F : GL_RGBA8, 0);
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                resolve_color_.get());
    if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return failure("the MSAA resolve framebuffer is incomplete");
  }
  if (std::string e = gl::drain_errors(gl_); !e.empty())
    return failure("creating the framebuffer failed: " + e);
  width_ = w;
  height_ = h;
  samples_ = samples;
  is_float_ = is_float;
  float_samples_ = float_samples;
  return Ok{};
}

void RenderTarget::resolve() {
  if (samples_ <= 1) return;
  gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, draw_fbo_.get());
  gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_.get());
  gl_.BlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT,
                      GL_NEAREST);
}

void RenderTarget::read_back(bool float_output, Image& image, FloatImage& float_image) {
  gl_.BindFramebuffer(GL_FRAMEBUFFER, samples_ > 1 ? resolve_fbo_.get() : draw_fbo_.get());
  gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
  const std::size_t w = static_cast<std::size_t>(width_);
  const std::size_t h = static_cast<std::size_t>(height_);
  image.width = width_;
  image.height = height_;
  image.rgba.resize(w * h * 4);  // reuses the storage of an earlier render
  if (float_output) {
    std::vector<float> raw(w * h * 4);
    gl_.ReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, raw.data());
    float_image.width = width_;
    float_image.height = height_;
    float_image.rgba.resize(raw.size());
    for (std::size_t y = 0; y < h; ++y)
      for (std::size_t i = 0; i < w * 4; ++i)
        float_image.rgba[y * w * 4 + i] = raw[(h - 1 - y) * w * 4 + i];
    image = quantize(float_image);
  } else if (pack_invert_) {
    gl_.PixelStorei(kPackInvertMesa, GL_TRUE);
    gl_.ReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
    gl_.PixelStorei(kPackInvertMesa, GL_FALSE);
  } else {
    readback_.resize(w * h * 4);
    gl_.ReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, readback_.data());
    for (std::size_t y = 0; y < h; ++y)
      std::memcpy(&image.rgba[y * w * 4], &readback_[(h - 1 - y) * w * 4], w * 4);
  }
  gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
}

void RenderTarget::read_depth(const glm::dmat4& projection, std::vector<float>& depth) {
  const std::size_t w = static_cast<std::size_t>(width_);
  const std::size_t h = static_cast<std::size_t>(height_);
  gl::Framebuffer single;
  gl::Renderbuffer single_depth;
  if (samples_ > 1) {
    single = gl::Framebuffer::create(gl_);
    single_depth = gl::Renderbuffer::create(gl_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, single_depth.get());
    gl_.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_DEPTH_COMPONENT24, width_, height_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, single.get());
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                single_depth.get());
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, draw_fbo_.get());
    gl_.BindFramebuffer(GL_DRAW_FRAMEBUFFER, single.get());
    gl_.BlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_DEPTH_BUFFER_BIT,
                        GL_NEAREST);
  }
  gl_.BindFramebuffer(GL_FRAMEBUFFER, samples_ > 1 ? single.get() : draw_fbo_.get());
  gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
  std::vector<float> raw(w * h);
  gl_.ReadPixels(0, 0, width_, height_, GL_DEPTH_COMPONENT, GL_FLOAT, raw.data());
  gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
  // clip = P * eye with eye = (x, y, z, 1): z_ndc = (P22 z + P32) / (P23 z + P33), solved for
  // z (glm is column-major: P[column][row]).
  const double p22 = projection[2][2], p32 = projection[3][2];
  const double p23 = projection[2][3], p33 = projection[3][3];
  depth.resize(w * h);
  for (std::size_t y = 0; y < h; ++y) {
    for (std::size_t x = 0; x < w; ++x) {
      const double window = raw[(h - 1 - y) * w + x];
      float& out = depth[y * w + x];
      if (window >= 1.0) {
        out = std::numeric_limits<float>::infinity();
        continue;
      }
      const double ndc = 2.0 * window - 1.0;
      const double z = (p32 - ndc * p33) / (ndc * p23 - p22);
      out = static_cast<float>(-z);
    }
  }
}

}  // namespace shadepipe::detail
