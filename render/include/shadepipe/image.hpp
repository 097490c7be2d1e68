// CPU images: 8-bit RGBA with unassociated (straight) alpha, rows top to bottom, and the
// float image the renderers produce before quantising.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace shadepipe {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  ///< width * height * 4 bytes, top row first

  std::uint8_t* pixel(int x, int y) { return &rgba[(std::size_t(y) * width + x) * 4]; }
  const std::uint8_t* pixel(int x, int y) const { return &rgba[(std::size_t(y) * width + x) * 4]; }
  bool opaque() const {
    for (std::size_t i = 3; i < rgba.size(); i += 4)
      if (rgba[i] != 255) return false;
    return true;
  }
};

/// Linear float RGBA, top row first: what the reference renderer computes.
struct FloatImage {
  int width = 0;
  int height = 0;
  std::vector<double> rgba;

  double* pixel(int x, int y) { return &rgba[(std::size_t(y) * width + x) * 4]; }
  const double* pixel(int x, int y) const { return &rgba[(std::size_t(y) * width + x) * 4]; }
};

/// The quantisation of docs/MODEL.md#the-reflection-model: round(255 * clamp(v, 0, 1)); NaN maps to
/// 0.
inline std::uint8_t quantize(double v) {
  if (!(v > 0.0)) return 0;
  if (v >= 1.0) return 255;
  return static_cast<std::uint8_t>(std::lround(v * 255.0));
}

inline Image quantize(const FloatImage& f) {
  Image out{f.width, f.height, std::vector<std::uint8_t>(f.rgba.size())};
  for (std::size_t i = 0; i < f.rgba.size(); ++i) out.rgba[i] = quantize(f.rgba[i]);
  return out;
}

}  // namespace shadepipe
