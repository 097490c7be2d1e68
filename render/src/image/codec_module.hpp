// The boundary between the render library and its OpenImageIO module (libshadepipe_oiio.so,
// src/oiio/oiio_codec.cpp). The module is dlopen()ed on first need (image_codec.cpp), so
// the interface is an abstract class of plain standard types only: the module needs no
// symbol of the library, and nothing of OpenImageIO shows through. kCodecAbi changes
// whenever this header does, and the loader refuses a module of another version.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace shadepipe::detail {

inline constexpr int kCodecAbi = 1;

/// The name of the module's one exported function, `extern "C" CodecModule* NAME()`: a
/// pointer to a stateless codec that lives as long as the module is loaded.
inline constexpr const char* kCodecEntryPoint = "shadepipe_oiio_codec_v1";

/// What went wrong, as the library's ErrorCode will say it.
enum class CodecFailure { none, decode, limit, encode };

struct CodecOutcome {
  CodecFailure failure = CodecFailure::none;
  std::string message;
  bool ok() const { return failure == CodecFailure::none; }
};

/// An image to write: `channels` interleaved float values per pixel, rows top first.
struct CodecPixels {
  int width = 0, height = 0;
  std::vector<std::string> channel_names;  ///< "R", "G", "B", "A", then "Z" for depth
  const float* values = nullptr;           ///< width * height * channels
};

/// "exr" (half or float samples, zip compression) or "tiff" (16-bit unsigned, RGBA only).
struct CodecEncodeOptions {
  std::string format;
  bool half = true;  ///< exr: half samples rather than float
};

/// What a file's header says, read before any pixel is decoded.
struct CodecHeader {
  std::string format;  ///< OpenImageIO's name: "openexr", "tiff", "jpeg", "png", ...
  int width = 0, height = 0, channels = 0;
  int bits = 8;           ///< bits per sample
  bool is_float = false;  ///< half, float or double samples
  int subimages = 1;
};

/// Decoded pixels as straight RGBA floats (grey replicated, missing alpha 1), rows top first.
struct CodecImage {
  CodecHeader header;
  std::vector<float> rgba;
};

class CodecModule {
 public:
  virtual ~CodecModule() = default;
  virtual int abi() const = 0;
  /// OpenImageIO's version string.
  virtual std::string version() const = 0;
  /// Writes `pixels` in memory (never a temporary file).
  virtual CodecOutcome encode(const CodecPixels& pixels, const CodecEncodeOptions& options,
                              std::vector<std::uint8_t>& out) const = 0;
  /// Reads the header only (limit checks come before decoding).
  virtual CodecOutcome header(std::span<const std::uint8_t> bytes, CodecHeader& out) const = 0;
  /// Decodes the first subimage, unassociated alpha kept; fails with `limit` before
  /// decoding when the header declares more than max_pixels pixels or more than max_bytes
  /// bytes of decoded floats.
  virtual CodecOutcome decode(std::span<const std::uint8_t> bytes, std::uint64_t max_pixels,
                              std::uint64_t max_bytes, CodecImage& out) const = 0;
};

}  // namespace shadepipe::detail
