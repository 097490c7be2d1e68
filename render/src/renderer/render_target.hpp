// The framebuffer a render draws into, and the way its pixels come back. Storage choices
// rather than drawing ones, so they live apart from the frame: the colour format (8-bit,
// float throughout, or float samples resolved into 8 bits), the multisampled buffer and
// its resolve into a single-sample one, and three readbacks: floats (rows flipped on the
// CPU, then quantised), 8-bit rows the driver delivers top-down (GL_MESA_pack_invert), or
// 8-bit rows flipped by a copy from a buffer kept between renders. The target is kept
// while the size, samples and format stay the same.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>

#include "gl/gl_api.hpp"
#include "gl/handles.hpp"

namespace shadepipe::detail {

class RenderTarget {
 public:
  /// Asks the current context whether it can read rows top-down (GL_MESA_pack_invert).
  explicit RenderTarget(const gl::Api& gl);

  /// The framebuffer of a w x h image with `samples` samples (0 or 1: none). `is_float`:
  /// float colour throughout (RenderOptions::float_output). `float_samples`: float samples
  /// resolved into an 8-bit image, so that per-sample colours are rounded to 8 bits once,
  /// after the resolve averages them, rather than once per sample and again after it.
  /// Fails with gl_error when a framebuffer is incomplete or GL errors arise; the target is
  /// then empty.
  Status ensure(int w, int h, int samples, bool is_float, bool float_samples);

  /// The framebuffer draws go to (multisampled when samples > 1).
  GLuint draw_framebuffer() const { return draw_fbo_.get(); }
  bool multisampled() const { return samples_ > 1; }

  /// Resolves the samples into the single-sample buffer that read_back reads; nothing
  /// without samples.
  void resolve();

  /// Reads the image back into `image` (reusing its storage) and, with `float_output`,
  /// `float_image`, whose quantisation `image` then is. Unbinds the framebuffer.
  void read_back(bool float_output, Image& image, FloatImage& float_image);

  /// Reads the depth buffer back (under MSAA through a depth blit into a single-sample
  /// buffer made for the call) and turns each window depth into the eye-space distance
  /// along the view axis, in double, with `projection` (perspective or orthographic);
  /// +infinity where the buffer still holds its clear value 1. Top row first.
  void read_depth(const glm::dmat4& projection, std::vector<float>& depth);

 private:
  const gl::Api& gl_;
  int width_ = 0, height_ = 0, samples_ = 0;
  bool is_float_ = false;
  /// The multisampled buffer holds floats while the image is 8-bit (float_samples above).
  bool float_samples_ = false;
  gl::Framebuffer draw_fbo_;  // multisampled when samples > 1
  gl::Renderbuffer draw_color_, draw_depth_;
  gl::Framebuffer resolve_fbo_;  // only when samples > 1
  gl::Renderbuffer resolve_color_;
  /// GL_MESA_pack_invert: glReadPixels can deliver rows top-down, straight into the Image.
  bool pack_invert_ = false;
  /// Bottom-up rows when the driver cannot invert; kept, since fresh memory costs a page
  /// fault per 4 KiB on first touch (tens of microseconds each on some virtual machines).
  std::vector<std::uint8_t> readback_;
};

}  // namespace shadepipe::detail
