// libFuzzer target: the PNG encoder (render/src/image/png.cpp, our writer over our fast deflate
// and libdeflate) and, for a round trip, the libpng decoder behind decode_png.
//
// Input: byte 0 picks the mode; the rest is read with FuzzedDataProvider.
//   even  encode: width and height in 1..256 (at most 4096 pixels but for one input in
//         32), the alpha (all 255, as read, or all 255 but one pixel), compression
//         kPngFast (-1: image/fast_deflate.cpp) or 0..12,
//         filter, allow_rgb, parallel, and the pixels (the remaining bytes, repeated to
//         fill the image). The PNG must decode to exactly the same pixels, be RGB exactly
//         when allowed and opaque, and be byte for byte what a reused PngEncoder writes.
//         One input in 16 instead breaks the Image (a size of 0, a pixel buffer a byte
//         short or long), which must fail with image_encode.
//   odd   decode: the rest as a PNG file for decode_png (what `shadepipe compare` reads).
//         When it decodes, the image is well formed, and encoding (at the default level)
//         and decoding it again gives the same pixels.
#include <fuzzer/FuzzedDataProvider.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <shadepipe/image.hpp>
#include <shadepipe/png.hpp>

#include "fuzz_support.hpp"

namespace {

using shadepipe::fuzz::check;
using namespace shadepipe;

void check_round_trip(const Image& image, const PngOptions& options) {
  auto png = encode_png(image, options);
  check(png.ok(), "a well-formed image encodes");
  check(png->size() > 33, "a PNG holds at least its signature and IHDR");
  const bool rgb = options.allow_rgb && image.opaque();
  check((*png)[25] == (rgb ? 2 : 6), "colour type RGB exactly when allowed and opaque");

  static PngEncoder reused;  // kept across inputs, as a worker keeps it across renders
  auto again = reused.encode(image, options);
  check(again.ok() && again.value() == png.value(), "PngEncoder writes what encode_png writes");

  auto decoded = decode_png(png.value());
  check(decoded.ok(), "our PNG decodes with libpng");
  check(decoded->width == image.width && decoded->height == image.height, "same size back");
  check(decoded->rgba == image.rgba, "the same pixels back");
}

void fuzz_encode(FuzzedDataProvider& p) {
  Image image;
  image.width = p.ConsumeIntegralInRange(1, 256);
  image.height = p.ConsumeIntegralInRange(1, 256);
  const int alpha = p.ConsumeIntegralInRange(0, 2);
  PngOptions options;
  options.compression = p.ConsumeIntegralInRange(kPngFast, 12);
  // Per-byte work is costly under the fuzzer's comparison tracing (and libdeflate's levels
  // 10 to 12 are slow by design): most images are kept to 4096 pixels, so that a run does
  // hundreds of executions a second; one in 32 may be the full 256 x 256.
  const bool big = p.ConsumeIntegralInRange(0, 31) == 0;
  const int max_pixels = big ? 65536 : 4096;
  image.height = std::min(image.height, std::max(1, max_pixels / image.width));
  options.filter = static_cast<PngFilter>(p.ConsumeIntegralInRange(0, 4));
  options.allow_rgb = p.ConsumeBool();
  options.parallel = p.ConsumeBool();
  const int broken = p.ConsumeIntegralInRange(0, 15);
  const std::vector<std::uint8_t> bytes = p.ConsumeRemainingBytes<std::uint8_t>();

  const std::size_t n = std::size_t(image.width) * std::size_t(image.height) * 4;
  image.rgba.resize(n);
  for (std::size_t i = 0; i < n && !bytes.empty(); i += bytes.size())
    std::copy_n(bytes.begin(), std::min(bytes.size(), n - i), image.rgba.begin() + i);
  if (alpha != 1)
    for (std::size_t i = 3; i < n; i += 4) image.rgba[i] = 255;
  if (alpha == 2) image.rgba[(bytes.size() % (n / 4)) * 4 + 3] = bytes.empty() ? 0 : bytes[0] / 2;

  if (broken == 0) {
    switch (bytes.size() % 3) {
      case 0:
        image.width = 0;
        break;
      case 1:
        image.rgba.pop_back();
        break;
      default:
        image.rgba.push_back(0);
        break;
    }
    auto png = encode_png(image, options);
    check(!png.ok() && png.error().code == ErrorCode::image_encode,
          "a malformed image fails with image_encode");
    return;
  }
  check_round_trip(image, options);
}

void fuzz_decode(std::span<const std::uint8_t> file) {
  auto decoded = decode_png(file);
  if (!decoded) {
    check(decoded.error().code == ErrorCode::image_decode, "a bad PNG fails with image_decode");
    return;
  }
  const Image& image = decoded.value();
  check(image.width >= 1 && image.height >= 1, "a decoded image has a size");
  check(std::uint64_t(image.width) * std::uint64_t(image.height) <= kMaxDecodePixels,
        "no larger than kMaxDecodePixels");
  check(image.rgba.size() == std::size_t(image.width) * std::size_t(image.height) * 4,
        "four bytes per pixel");
  if (image.rgba.size() <= std::size_t{1} << 22) check_round_trip(image, PngOptions{});
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  if (data[0] & 1) {
    fuzz_decode(std::span<const std::uint8_t>(data + 1, size - 1));
    return 0;
  }
  FuzzedDataProvider p(data + 1, size - 1);
  fuzz_encode(p);
  return 0;
}
