// The fast PNG level (PngOptions::compression == kPngFast, the default): the
// scanlines filtered and compressed in one encoder written for throughput on rendered images.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace shadepipe::fast_deflate {

struct Kernels;

/// The filter of every row, or the per-row choice.
enum class RowFilter {
  none,
  up,
  paeth,
  choose,  ///< per row, whichever of None, Sub, Up, Average, Paeth leaves the most zero bytes
};

/// Reusable buffers of compress_rows(), kept by PngEncoder so that an encode per render
/// allocates nothing once warm.
struct Workspace {
  std::vector<std::uint8_t> filtered;  ///< the filtered scanlines, then sentinel bytes
  std::vector<std::uint8_t> rows;      ///< the zero row and two converted rows
  std::vector<std::uint32_t> runs;     ///< (start, length, distance index) of the matches
  /// The compressor to use (tests compare the instruction sets); nullptr: best_kernels().
  const Kernels* kernels = nullptr;
};

/// Largest number of bytes compress_image() writes for a zlib input (the filtered scanlines,
/// each led by its filter-type byte) of n bytes; also what compress_rows() writes for n bytes.
std::size_t bound(std::size_t n);

/// The row where compress_image() ends its first segment and starts its second (each its own
/// run of blocks; the first ends on a byte, with a sync flush), so that two threads can write
/// them (PngEncoder, where a core is free): height / 2 for images of 256 KiB of scanlines or
/// more, else 0 (one segment). Depends only on the image's size, so the bytes never depend on
/// how many threads wrote them.
std::size_t split_row(std::size_t height, std::size_t scanline_bytes);

/// One segment's raw deflate bytes, and the Adler-32 of its filtered rows.
struct Segment {
  std::size_t bytes;
  std::uint32_t adler;
};

/// Filters rows [y0, y1) of an RGBA image (as RGB when bpp is 3, dropping alpha; row y0 - 1
/// is the row above the first) and compresses them as raw deflate blocks into out, which holds
/// bound((y1 - y0) * (width * bpp + 1)) bytes: the last block final when `last`, else followed
/// by a sync flush. No match reaches before row y0.
Segment compress_rows(const std::uint8_t* rgba, std::size_t width, std::size_t y0, std::size_t y1,
                      std::size_t bpp, RowFilter filter, bool last, std::uint8_t* out,
                      Workspace& work);

/// The Adler-32 of two byte ranges one after the other, from theirs and the second's length.
std::uint32_t combine_adler(std::uint32_t first, std::uint32_t second, std::size_t second_bytes);

/// Filters the rows of an RGBA image (as RGB when bpp is 3, dropping alpha) and compresses
/// them as one zlib stream (RFC 1950 header, a dynamic-Huffman deflate block per 64 KiB of
/// scanlines, each with its own code, in the segments split_row() gives, Adler-32) into out,
/// which holds bound(height * (width * bpp + 1)) bytes; returns the bytes written. The only
/// matches are at distance 1 and bpp (runs of zeros or of one byte, a residual pixel that
/// repeats), of at least 16 bytes. The scanlines must be fewer than 2^32 bytes.
std::size_t compress_image(const std::uint8_t* rgba, std::size_t width, std::size_t height,
                           std::size_t bpp, RowFilter filter, std::uint8_t* out, Workspace& work);

/// Compresses in[0, n) as compress_image() compresses its filtered rows (for tests: any bytes,
/// not only scanlines). n must be below 2^32.
std::size_t compress(const std::uint8_t* in, std::size_t n, std::size_t pixel_bytes,
                     std::uint8_t* out, Workspace& work);

/// The compressor compiled for one instruction set (image/fast_deflate_impl.hpp). Every one
/// writes the same bytes.
struct Kernels {
  using CompressRows = decltype(&fast_deflate::compress_rows);
  using Compress = decltype(&fast_deflate::compress);
  const char* name;
  CompressRows compress_rows;
  Compress compress;
};

/// The compressor without vector instructions (the baseline where there is no SSE2).
const Kernels& portable_kernels();

/// The compressor every build has: SSE2 on x86-64, plain bytes elsewhere.
const Kernels& baseline_kernels();

/// The compressor for AVX2 (with BMI1, BMI2 and POPCNT), or nullptr where this build or this
/// CPU has none.
const Kernels* avx2_kernels();

/// The fastest compressor this CPU runs: what compress_rows(), compress_image() and compress()
/// use.
const Kernels& best_kernels();

}  // namespace shadepipe::fast_deflate
