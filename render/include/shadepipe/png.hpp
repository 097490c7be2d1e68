// PNG encode and decode. Encoding is our own writer, over our own fast deflate (kPngFast, the
// default) or libdeflate at a level (the hot path of every render: see BENCHMARKS.md);
// alpha is stored unassociated, exactly as in the Image, and an image whose alpha is all 255
// is written as RGB. Decoding uses libpng.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>

namespace shadepipe {

enum class PngFilter {
  none,       ///< fastest, largest files
  up,         ///< one subtraction per byte; close to adaptive on rendered images
  paeth,      ///< best single filter for photographic content, slower
  adaptive,   ///< per row: the smallest sum of absolute values (libpng's way); at kPngFast the most
              ///< zeros
  automatic,  ///< the level's own: adaptive at kPngFast, up at a libdeflate level (the default)
};

/// PngOptions::compression of the fast level, the default (issue 17): shadepipe's own filter and
/// deflate (image/fast_deflate.cpp), written for throughput: with its own filter (PngFilter::
/// automatic or adaptive) it picks each row's filter (None, Sub, Up, Average or Paeth: the most
/// zero bytes), finds matches at two distances only (the byte and the pixel before) and writes a
/// Huffman code per band of rows from the band's own counts. Compiled for SSE2 and AVX2 (chosen
/// at run time; the same bytes). On the canonical S1 render about 0.56 ms on one core, 4-5x less
/// than libdeflate's level 1, its file 1.16x level 1's and 1.48x that of libpng with zlib level
/// 6 and all filters; BENCHMARKS.md has the table. With PngFilter::none, up or paeth every row
/// gets that filter (larger files). From 256 KiB of scanlines the stream has two segments (the
/// first ends in a sync flush), the second written on a helper thread with PngOptions::parallel;
/// the bytes are the same either way. Images of 4 GiB of scanlines or more are compressed at
/// level 1 instead.
inline constexpr int kPngFast = -1;

struct PngOptions {
  /// kPngFast (the default), or a libdeflate level 0 (stored) .. 12 (smallest).
  int compression = kPngFast;
  PngFilter filter = PngFilter::automatic;
  bool allow_rgb = true;  ///< write colour type RGB when every alpha is 255
  /// For images of 256 KiB of scanlines or more, with a second core: at kPngFast, write the
  /// second of the stream's two segments on a helper thread (the bytes do not change); at
  /// libdeflate's fast levels (1 to 3), filter and compress the top 2/5 of the rows on a helper
  /// thread (zlib at level 1, ended by a sync flush) while this thread does the rest
  /// (libdeflate), both halves forming one valid zlib stream: about 1.6x faster on an idle
  /// second core, files about 10% larger. The output depends only on the image and the
  /// options, never on timing. Turn it off where every core is already busy (several render
  /// workers).
  bool parallel = true;
};

/// Encodes an image as an 8-bit RGBA PNG (RGB when options.allow_rgb and every alpha is 255),
/// bytes exactly as in the Image. Fails with ErrorCode::image_encode only on a malformed
/// Image (a size below 1, or rgba.size() != width * height * 4) or a level out of range.
Result<std::vector<std::uint8_t>> encode_png(const Image& image, const PngOptions& options = {});

/// An encoder that keeps its compressor and buffers from one call to the next, so that a
/// worker encoding an image per render allocates (and page-faults fresh memory) once rather
/// than per image, and keeps the helper thread of PngOptions::parallel (started on first
/// use). Same output and errors as encode_png. Not thread-safe: one per thread.
class PngEncoder {
 public:
  PngEncoder();
  ~PngEncoder();
  PngEncoder(PngEncoder&&) noexcept;
  PngEncoder& operator=(PngEncoder&&) noexcept;
  PngEncoder(const PngEncoder&) = delete;
  PngEncoder& operator=(const PngEncoder&) = delete;

  /// Encodes like encode_png.
  Result<std::vector<std::uint8_t>> encode(const Image& image, const PngOptions& options = {});

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Largest image decode_png accepts, in pixels (2^28: 1 GiB of RGBA), so that a small file
/// declaring a huge size cannot exhaust memory.
inline constexpr std::uint64_t kMaxDecodePixels = std::uint64_t{1} << 28;

/// Decodes any PNG libpng reads into 8-bit straight RGBA (palette, grey, 16-bit and
/// interlaced files included). Fails with ErrorCode::image_decode and libpng's message on
/// data that is not a PNG, is truncated or corrupt, or is larger than kMaxDecodePixels.
Result<Image> decode_png(std::span<const std::uint8_t> bytes);

}  // namespace shadepipe
