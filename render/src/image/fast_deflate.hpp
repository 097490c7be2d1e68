// The deflate of the "fast" PNG level (PngOptions::compression == kPngFast): a compressor
// written for throughput on filtered scanlines of rendered images rather than for size.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace shadepipe::fast_deflate {

/// Reusable buffers of compress(): the run list, kept by PngEncoder so
/// that an encode per render allocates nothing once warm.
struct Workspace {
  std::vector<std::uint32_t> runs;  ///< (start, length, distance index) of the matches found
};

/// Largest number of bytes compress() writes for n input bytes.
std::size_t bound(std::size_t n);

/// Compresses in[0, n) as one zlib stream (RFC 1950 header, one final dynamic-Huffman
/// deflate block, Adler-32) into out, which holds bound(n) bytes; returns the bytes written.
/// Matches are searched at three distances only: 1 (a run of one byte), pixel_bytes (the
/// pixel before) and row_bytes (the row above, when within deflate's 32 KiB window), eight
/// bytes at a time, so the input is read a few times at most; the one Huffman code comes from
/// the input's own counts. n must be below 2^32.
std::size_t compress(const std::uint8_t* in, std::size_t n, std::size_t pixel_bytes,
                     std::size_t row_bytes, std::uint8_t* out, Workspace& work);

}  // namespace shadepipe::fast_deflate
