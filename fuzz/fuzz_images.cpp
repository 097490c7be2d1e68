// libFuzzer target: the OpenImageIO decode path (render/src/oiio/oiio_codec.cpp behind
// shadepipe::ImageCodec::decode), what `op: compare` with a stored reference image and
// `shadepipe compare A B` read: EXR, TIFF and JPEG (PNG, which ImageCodec::decode hands to
// the library's own decode_png, is reached too).
//
// Input: the whole input is an image file, decoded with limits of 2^20 pixels and 64 MiB of
// floats (so a header declaring a huge image must be refused before decoding). A failure is
// image_decode or limit_exceeded, never anything else; a success is a well-formed image
// within the limits, and when its values are finite its float EXR encoding decodes to the
// same values. In a build without OpenImageIO the target only checks that loading fails
// with unsupported_format. OpenImageIO and its format libraries are not instrumented, so
// this is a crash-and-sanitizer target for the whole path more than a coverage-guided one.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include <shadepipe/image_codec.hpp>

#include "fuzz_support.hpp"

namespace {

using shadepipe::fuzz::check;
using namespace shadepipe;

void round_trip(const ImageCodec& codec, const DecodedImage& image) {
  if (std::size_t(image.width) * std::size_t(image.height) > 4096) return;
  for (const float v : image.rgba)
    if (!std::isfinite(v)) return;
  FloatImage f{image.width, image.height, {image.rgba.begin(), image.rgba.end()}};
  auto exr = codec.encode(f, ImageFormat::exr, true);
  check(exr.ok(), "a decoded image encodes as float EXR");
  auto again = codec.decode(exr.value());
  check(again.ok(), "our EXR decodes");
  check(again->width == image.width && again->height == image.height, "same size back");
  check(again->rgba == image.rgba, "the same float values back");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto codec = ImageCodec::load(ImageFormat::exr);
  if (!codec) {
    check(codec.error().code == ErrorCode::unsupported_format,
          "a missing module is unsupported_format");
    return 0;
  }
  DecodeLimits limits;
  limits.max_pixels = std::uint64_t{1} << 20;
  limits.max_bytes = std::uint64_t{64} << 20;
  auto decoded = codec.value()->decode(std::span<const std::uint8_t>(data, size), limits);
  if (!decoded) {
    const ErrorCode code = decoded.error().code;
    check(code == ErrorCode::image_decode || code == ErrorCode::limit_exceeded,
          "a bad file fails with image_decode or limit_exceeded");
    return 0;
  }
  const DecodedImage& image = decoded.value();
  check(image.width >= 1 && image.height >= 1, "a decoded image has a size");
  check(std::uint64_t(image.width) * std::uint64_t(image.height) <= limits.max_pixels,
        "no larger than the pixel limit");
  check(image.rgba.size() == std::size_t(image.width) * std::size_t(image.height) * 4,
        "four floats per pixel");
  check(image.channels >= 1, "at least one channel");
  round_trip(*codec.value(), image);
  return 0;
}
