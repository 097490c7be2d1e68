// Image formats beyond 8-bit PNG: EXR (half or float, linear, optionally with a Z channel)
// and 16-bit TIFF written from a float image, and PNG, EXR, TIFF and JPEG read into straight
// float RGBA. OpenImageIO does the work from a module of its own (libshadepipe_oiio.so) that
// ImageCodec::load() dlopen()s on first use, so that a process that only ever writes PNG
// never maps OpenImageIO. A build without it (SHADEPIPE_WITH_OIIO=OFF) has the same API and
// answers unsupported_format.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>

namespace shadepipe {

enum class ImageFormat { png, exr, tiff, jpeg };

/// "png", "exr", "tiff", "jpeg".
std::string_view to_string(ImageFormat format);
/// The reply's blob type: "image/png", "image/x-exr", "image/tiff", "image/jpeg".
std::string_view mime_type(ImageFormat format);
/// The format a file's first bytes announce (PNG, EXR, TIFF or JPEG signature), if any.
std::optional<ImageFormat> sniff_image_format(std::span<const std::uint8_t> bytes);

/// Decoded pixels: straight (unassociated) RGBA floats, rows top first; grey files have
/// their value in R, G and B, files without alpha an alpha of 1. 8-bit files decode to
/// level / 255 (to float rounding: quantize() gives the level back).
struct DecodedImage {
  int width = 0, height = 0;
  ImageFormat format = ImageFormat::png;
  int channels = 0;       ///< channels the file stores
  int bits = 8;           ///< bits per sample in the file
  bool is_float = false;  ///< the file stores half, float or double samples
  std::vector<float> rgba;
};

/// What a decode may cost, checked against the header before any pixel is decoded.
struct DecodeLimits {
  std::uint64_t max_pixels = std::uint64_t{1} << 28;
  std::uint64_t max_bytes = std::uint64_t{1} << 30;  ///< of decoded floats
  std::uint64_t max_file_bytes = std::uint64_t{1} << 30;
};

/// Whether this build has the OpenImageIO module at all (SHADEPIPE_WITH_OIIO).
bool image_codec_built();

/// The loaded OpenImageIO module. Loading keeps one copy per process however often it is
/// called; the object keeps the module mapped while it lives.
class ImageCodec {
 public:
  /// Loads the module the first time (libshadepipe_oiio.so in a folder shadepipe/ beside
  /// libshadepipe_render.so, in the install libdir, or in the build tree). `format` names what
  /// needed it, for the error: unsupported_format ("exr output needs OpenImageIO, which this build
  /// leaves out") when the build has no module or it cannot be loaded (the message says why).
  static Result<std::shared_ptr<const ImageCodec>> load(ImageFormat format);
  ~ImageCodec();
  ImageCodec(const ImageCodec&) = delete;
  ImageCodec& operator=(const ImageCodec&) = delete;

  /// OpenImageIO's version, e.g. "2.4.7".
  std::string version() const;

  /// Writes `color` (linear RGBA, top row first) as EXR (half samples, or float with
  /// `exr_float`; unclamped; with a float Z channel when `depth` is given: width * height
  /// values) or as 16-bit TIFF (clamped to [0, 1], round(65535 v); `depth` must be null).
  /// Alpha is stored unassociated. In memory, zip compression. Fails with image_encode.
  Result<std::vector<std::uint8_t>> encode(const FloatImage& color, ImageFormat format,
                                           bool exr_float = false,
                                           const std::vector<float>* depth = nullptr) const;

  /// Decodes a PNG, EXR, TIFF or JPEG file's first image. Fails with image_decode on other
  /// or broken data, limit_exceeded when the file or what its header declares is past
  /// `limits` (checked before decoding). PNG goes through decode_png (png.hpp), as
  /// everywhere in the service: 8-bit levels, a 16-bit file reduced to 8 (`bits` still says
  /// 16); the others through OpenImageIO.
  Result<DecodedImage> decode(std::span<const std::uint8_t> bytes,
                              const DecodeLimits& limits = {}) const;

  struct Module;

 private:
  explicit ImageCodec(std::shared_ptr<Module> module);
  std::shared_ptr<Module> module_;
};

/// The folder the module is loaded from (for a sandbox's read rules); empty when this build
/// has none or it is not found.
std::string image_codec_directory();

}  // namespace shadepipe
