// PNG encode and decode. Encoding is our own writer over libdeflate (the hot path of every
// render: see BENCHMARKS.md); alpha is stored unassociated, exactly as in the Image, and an
// image whose alpha is all 255 is written as RGB. Decoding uses libpng.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>

namespace shadepipe {

enum class PngFilter {
  none,      ///< fastest, largest files
  up,        ///< one subtraction per byte; close to adaptive on rendered images
  paeth,     ///< best single filter for photographic content, slower
  adaptive,  ///< per row, the filter with the smallest sum of absolute values (libpng's way)
};

struct PngOptions {
  int compression = 1;  ///< libdeflate level 0 (stored) .. 12 (smallest)
  PngFilter filter = PngFilter::up;
  bool allow_rgb = true;  ///< write colour type RGB when every alpha is 255
};

/// Encodes an image; fails only on a malformed Image (size mismatch) or a level out of range.
Result<std::vector<std::uint8_t>> encode_png(const Image& image, const PngOptions& options = {});

/// Decodes any PNG libpng reads into 8-bit straight RGBA.
Result<Image> decode_png(std::span<const std::uint8_t> bytes);

}  // namespace shadepipe
