// PNG writer and reader: round trips must be byte-exact (straight alpha, never premultiplied),
// opaque images come out as RGB, and malformed input gives typed errors.
#include <shadepipe/png.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <tuple>
#include <vector>

namespace shadepipe {
namespace {

Image random_image(int width, int height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  Image image{width, height, std::vector<std::uint8_t>(std::size_t(width) * height * 4)};
  for (auto& b : image.rgba) b = static_cast<std::uint8_t>(byte(rng));
  return image;
}

/// A smooth image with some structure, closer to a render than noise is.
Image gradient_image(int width, int height, bool opaque) {
  Image image{width, height, std::vector<std::uint8_t>(std::size_t(width) * height * 4)};
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      std::uint8_t* p = image.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(x * 255 / width);
      p[1] = static_cast<std::uint8_t>(y * 255 / height);
      p[2] = static_cast<std::uint8_t>((x * y) % 256);
      p[3] = opaque ? 255 : static_cast<std::uint8_t>((x + y) % 256);
    }
  return image;
}

/// The colour type byte of the IHDR chunk (signature 8, length 4, type 4, then 9 bytes in).
int colour_type(const std::vector<std::uint8_t>& png) {
  return png.size() > 25 ? png[25] : -1;
}

Image round_trip(const Image& image, const PngOptions& options) {
  auto png = encode_png(image, options);
  EXPECT_TRUE(png.ok()) << (png.ok() ? "" : png.error().message);
  if (!png.ok()) return {};
  auto decoded = decode_png(*png);
  EXPECT_TRUE(decoded.ok()) << (decoded.ok() ? "" : decoded.error().message);
  if (!decoded.ok()) return {};
  return std::move(decoded).value();
}

const char* filter_name(PngFilter f) {
  switch (f) {
    case PngFilter::none:
      return "none";
    case PngFilter::up:
      return "up";
    case PngFilter::paeth:
      return "paeth";
    case PngFilter::adaptive:
      return "adaptive";
    case PngFilter::automatic:
      return "automatic";
  }
  return "?";
}

class PngRoundTrip : public ::testing::TestWithParam<std::tuple<PngFilter, int>> {};

TEST_P(PngRoundTrip, RandomOddSizedImagesAreByteExact) {
  const auto [filter, level] = GetParam();
  const int sizes[][2] = {{1, 1}, {3, 5}, {17, 9}, {31, 1}, {1, 13}, {67, 33}};
  std::uint32_t seed = 1;
  for (const auto& size : sizes) {
    for (bool allow_rgb : {true, false}) {
      const Image image = random_image(size[0], size[1], seed++);
      const Image out = round_trip(image, PngOptions{level, filter, allow_rgb});
      EXPECT_EQ(out.width, image.width);
      EXPECT_EQ(out.height, image.height);
      EXPECT_EQ(out.rgba, image.rgba) << size[0] << " x " << size[1] << ", filter "
                                      << filter_name(filter) << ", level " << level;
    }
  }
}

TEST_P(PngRoundTrip, StructuredImagesAreByteExact) {
  const auto [filter, level] = GetParam();
  for (bool opaque : {true, false}) {
    const Image image = gradient_image(101, 47, opaque);
    const Image out = round_trip(image, PngOptions{level, filter, true});
    EXPECT_EQ(out.rgba, image.rgba)
        << "opaque " << opaque << ", filter " << filter_name(filter) << ", level " << level;
  }
}

INSTANTIATE_TEST_SUITE_P(FiltersAndLevels, PngRoundTrip,
                         ::testing::Combine(::testing::Values(PngFilter::none, PngFilter::up,
                                                              PngFilter::paeth, PngFilter::adaptive,
                                                              PngFilter::automatic),
                                            ::testing::Values(kPngFast, 0, 1, 6, 12)),
                         [](const auto& param_info) {
                           const int level = std::get<1>(param_info.param);
                           return std::string(filter_name(std::get<0>(param_info.param))) +
                                  "_level" + (level == kPngFast ? "fast" : std::to_string(level));
                         });

TEST(Png, ReusedEncoderGivesTheSameBytesAsEncodePng) {
  // Sizes, levels, filters and colour types change between calls: the kept buffers and
  // compressor must never leak state from one image into the next.
  PngEncoder encoder;
  const int sizes[][2] = {{64, 64}, {3, 2}, {65, 70}, {1, 1}, {200, 3}};
  std::uint32_t seed = 100;
  int level = 0;
  for (const auto& size : sizes) {
    for (PngFilter filter : {PngFilter::up, PngFilter::adaptive, PngFilter::none}) {
      for (bool opaque : {false, true}) {
        const Image image = opaque ? gradient_image(size[0], size[1], true)
                                   : random_image(size[0], size[1], seed++);
        const PngOptions options{level, filter, true};
        level = (level + 1 + 5) % 14 - 1;  // kPngFast (-1) and 0 .. 12, in turn
        auto reused = encoder.encode(image, options);
        auto fresh = encode_png(image, options);
        ASSERT_TRUE(reused.ok() && fresh.ok());
        EXPECT_EQ(*reused, *fresh);
        auto decoded = decode_png(*reused);
        ASSERT_TRUE(decoded.ok());
        EXPECT_EQ(decoded->rgba, image.rgba);
      }
    }
  }
  // An error leaves the encoder usable.
  EXPECT_FALSE(encoder.encode(Image{2, 2, {}}).ok());
  EXPECT_TRUE(encoder.encode(random_image(5, 5, 1)).ok());
}

TEST(Png, ParallelEncodeDecodesToTheSameImageAsTheSerialOne) {
  // Large enough for the helper thread (256 KiB of scanlines): RGB and RGBA, an odd height
  // (the split row), every filter, each fast level, random and smooth content. A reused
  // encoder switches between the two paths and sizes without carrying state over.
  PngEncoder encoder;
  std::uint32_t seed = 7;
  for (const auto& [w, h] : {std::pair{512, 512}, std::pair{333, 257}, std::pair{1024, 300}}) {
    for (bool opaque : {true, false}) {
      for (bool noise : {false, true}) {
        const Image image = noise ? random_image(w, h, seed++) : gradient_image(w, h, opaque);
        for (PngFilter filter :
             {PngFilter::none, PngFilter::up, PngFilter::paeth, PngFilter::adaptive}) {
          for (int level : {1, 2, 3}) {
            SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + " filter " +
                         filter_name(filter) + " level " + std::to_string(level) +
                         (noise ? " noise" : " gradient") + (opaque ? " opaque" : ""));
            PngOptions options{level, filter, true};
            options.parallel = true;
            auto parallel = encoder.encode(image, options);
            options.parallel = false;
            auto serial = encoder.encode(image, options);
            ASSERT_TRUE(parallel.ok() && serial.ok());
            auto decoded = decode_png(*parallel);
            ASSERT_TRUE(decoded.ok()) << decoded.error().message;
            EXPECT_EQ(decoded->rgba, image.rgba);
            EXPECT_EQ(colour_type(*parallel), colour_type(*serial));
            // Deterministic: the same input gives the same bytes, whatever the timing.
            options.parallel = true;
            auto again = encoder.encode(image, options);
            ASSERT_TRUE(again.ok());
            EXPECT_EQ(*again, *parallel);
          }
        }
      }
    }
  }
}

TEST(Png, ParallelEncodeNeverDoublesTheSerialSize) {
  // The helper's zlib part compresses less than libdeflate: about 13% more bytes on the
  // canonical S1 render (BENCHMARKS.md), most on content whose rows repeat an exact
  // pattern (long-distance matches), as here, where it is about 1.7x.
  const Image image = gradient_image(800, 600, true);
  PngOptions options;
  options.parallel = false;
  auto serial = encode_png(image, options);
  options.parallel = true;
  auto parallel = encode_png(image, options);
  ASSERT_TRUE(serial.ok() && parallel.ok());
  EXPECT_LT(parallel->size(), serial->size() * 2);
}

TEST(Png, HalfTransparentPixelIsNotPremultiplied) {
  Image image{1, 1, {200, 100, 50, 128}};
  auto png = encode_png(image);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(colour_type(*png), 6);
  auto decoded = decode_png(*png);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  EXPECT_EQ(decoded->rgba, (std::vector<std::uint8_t>{200, 100, 50, 128}));
}

TEST(Png, StartsWithTheSignatureAndEndsWithIend) {
  auto png = encode_png(random_image(4, 4, 7));
  ASSERT_TRUE(png.ok());
  const std::vector<std::uint8_t> signature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  ASSERT_GE(png->size(), 8u + 25u + 12u + 12u);
  EXPECT_TRUE(std::equal(signature.begin(), signature.end(), png->begin()));
  EXPECT_EQ(std::string(png->begin() + 12, png->begin() + 16), "IHDR");
  EXPECT_EQ(std::string(png->end() - 8, png->end() - 4), "IEND");
}

TEST(Png, OpaqueImageIsWrittenAsRgbAndDecodesWithAlpha255) {
  const Image image = gradient_image(13, 7, true);
  auto png = encode_png(image);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(colour_type(*png), 2);
  auto decoded = decode_png(*png);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  EXPECT_EQ(decoded->rgba, image.rgba);
  for (std::size_t i = 3; i < decoded->rgba.size(); i += 4) ASSERT_EQ(decoded->rgba[i], 255);
}

TEST(Png, OpaqueImageKeepsAlphaWhenRgbIsNotAllowed) {
  auto png = encode_png(gradient_image(13, 7, true), PngOptions{1, PngFilter::up, false});
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(colour_type(*png), 6);
}

TEST(Png, OneTranslucentPixelKeepsTheAlphaChannel) {
  Image image = gradient_image(40, 40, true);
  image.pixel(39, 39)[3] = 254;
  auto png = encode_png(image);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(colour_type(*png), 6);
}

TEST(Png, GarbageFailsToDecode) {
  const std::vector<std::uint8_t> garbage = {'n', 'o', 't', ' ', 'a', ' ', 'p', 'n', 'g', 0, 1, 2};
  auto decoded = decode_png(garbage);
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.error().code, ErrorCode::image_decode);
  EXPECT_FALSE(decoded.error().message.empty());

  auto empty = decode_png({});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::image_decode);
}

TEST(Png, TruncatedFileFailsToDecode) {
  auto png = encode_png(random_image(64, 64, 3));
  ASSERT_TRUE(png.ok());
  for (std::size_t keep : {png->size() / 2, png->size() - 13, std::size_t{40}, std::size_t{8}}) {
    const std::vector<std::uint8_t> cut(png->begin(), png->begin() + std::ptrdiff_t(keep));
    auto decoded = decode_png(cut);
    ASSERT_FALSE(decoded.ok()) << "kept " << keep << " of " << png->size() << " bytes";
    EXPECT_EQ(decoded.error().code, ErrorCode::image_decode);
  }
}

TEST(Png, CorruptDataFailsToDecode) {
  auto png = encode_png(random_image(32, 32, 5));
  ASSERT_TRUE(png.ok());
  std::vector<std::uint8_t> bad = *png;
  bad[bad.size() / 2] ^= 0xff;  // inside IDAT: the CRC no longer matches
  auto decoded = decode_png(bad);
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.error().code, ErrorCode::image_decode);
}

TEST(Png, MalformedImagesFailToEncode) {
  Image short_data{4, 4, std::vector<std::uint8_t>(4 * 4 * 4 - 1)};
  auto a = encode_png(short_data);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error().code, ErrorCode::image_encode);

  Image empty{0, 0, {}};
  auto b = encode_png(empty);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().code, ErrorCode::image_encode);

  Image negative{-1, 4, {}};
  EXPECT_FALSE(encode_png(negative).ok());
}

TEST(Png, CompressionLevelOutOfRangeFails) {
  // -1 is kPngFast since issue 17, so -2 is the first level below the range.
  const Image image = random_image(2, 2, 9);
  for (int level : {-2, 13}) {
    auto png = encode_png(image, PngOptions{level, PngFilter::up, true});
    ASSERT_FALSE(png.ok()) << "level " << level;
    EXPECT_EQ(png.error().code, ErrorCode::image_encode);
  }
}

TEST(Png, HigherLevelsAreNotLargerOnStructuredImages) {
  const Image image = gradient_image(128, 128, false);
  auto stored = encode_png(image, PngOptions{0, PngFilter::up, true});
  auto fast = encode_png(image, PngOptions{1, PngFilter::up, true});
  auto best = encode_png(image, PngOptions{12, PngFilter::up, true});
  ASSERT_TRUE(stored.ok() && fast.ok() && best.ok());
  EXPECT_GT(stored->size(), image.rgba.size());  // level 0 stores: slightly larger than raw
  EXPECT_LT(fast->size(), stored->size());
  EXPECT_LE(best->size(), fast->size());
}

}  // namespace
}  // namespace shadepipe
