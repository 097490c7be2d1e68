// The small PNGs of the platform results files (server/grading/small_png.hpp): a palette
// image decodes (libpng, through decode_png) to exactly the pixels it was made from when
// they have at most 256 colours, more colours are cut to 256, the box filter averages
// exactly, and the bytes depend on the pixels alone.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include <shadepipe/png.hpp>

#include "grading/small_png.hpp"

namespace shadepipe::server {
namespace {

Image make(int w, int h) {
  return {w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h * 4)};
}

void set(Image& image, int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b,
         std::uint8_t a) {
  std::uint8_t* p = image.pixel(x, y);
  p[0] = r;
  p[1] = g;
  p[2] = b;
  p[3] = a;
}

Image decode(const std::string& png) {
  auto image = decode_png(std::span(reinterpret_cast<const std::uint8_t*>(png.data()), png.size()));
  EXPECT_TRUE(image) << image.error().message;
  return image ? image.value() : Image{};
}

/// 20 x 13 pixels of 250 distinct colours (some translucent), repeated in a pattern.
Image few_colours() {
  Image image = make(20, 13);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const int c = (y * image.width + x) % 250;
      set(image, x, y, static_cast<std::uint8_t>(c), static_cast<std::uint8_t>(255 - c),
          static_cast<std::uint8_t>(c * 7), c % 5 == 0 ? static_cast<std::uint8_t>(c) : 255);
    }
  return image;
}

TEST(SmallPng, PaletteImageOfAtMost256ColoursDecodesToTheSamePixels) {
  const Image image = few_colours();
  const IndexedImage indexed = palette_reduce(image);
  EXPECT_EQ(indexed.colours(), 250u);
  const auto png = encode_indexed_png(indexed);
  ASSERT_TRUE(png) << png.error().message;
  // IHDR: bit depth 8, colour type 3 (palette); a tRNS chunk for the translucent entries.
  ASSERT_GT(png.value().size(), 33u);
  EXPECT_EQ(png.value().substr(12, 4), "IHDR");
  EXPECT_EQ(png.value()[24], 8);
  EXPECT_EQ(png.value()[25], 3);
  EXPECT_NE(png.value().find("PLTE"), std::string::npos);
  EXPECT_NE(png.value().find("tRNS"), std::string::npos);
  const Image back = decode(png.value());
  EXPECT_EQ(back.width, image.width);
  EXPECT_EQ(back.height, image.height);
  EXPECT_EQ(back.rgba, image.rgba);
}

TEST(SmallPng, OpaqueImageHasNoTransparencyChunkAndOneColourWorks) {
  Image image = make(3, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) set(image, x, y, 10, 20, 30, 255);
  const auto png = encode_indexed_png(palette_reduce(image));
  ASSERT_TRUE(png);
  EXPECT_EQ(png.value().find("tRNS"), std::string::npos);
  EXPECT_EQ(decode(png.value()).rgba, image.rgba);
}

TEST(SmallPng, MoreThan256ColoursAreCutTo256CloseOnes) {
  Image image = make(64, 64);  // 4096 colours: r and g ramps
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      set(image, x, y, static_cast<std::uint8_t>(x * 4), static_cast<std::uint8_t>(y * 4), 128,
          255);
  const IndexedImage indexed = palette_reduce(image);
  EXPECT_EQ(indexed.colours(), 256u);
  const auto png = encode_indexed_png(indexed);
  ASSERT_TRUE(png);
  const Image back = decode(png.value());
  ASSERT_EQ(back.rgba.size(), image.rgba.size());
  int worst = 0;
  for (std::size_t i = 0; i < image.rgba.size(); ++i)
    worst = std::max(worst, std::abs(int{back.rgba[i]} - int{image.rgba[i]}));
  // 4096 colours in 256 boxes of 4 x 4: no pixel is more than 8 levels from its box's mean.
  EXPECT_LE(worst, 8);
  EXPECT_EQ(encode_indexed_png(palette_reduce(image)).value(), png.value());
}

TEST(SmallPng, BoxFilterAveragesEachBoxAndIgnoresTransparentColour) {
  Image image = make(4, 2);
  set(image, 0, 0, 0, 0, 0, 255);
  set(image, 1, 0, 100, 100, 100, 255);
  set(image, 0, 1, 200, 0, 0, 255);
  set(image, 1, 1, 100, 40, 0, 255);
  set(image, 2, 0, 255, 255, 255, 255);
  set(image, 3, 0, 0, 0, 0, 0);  // transparent black lends no colour
  set(image, 2, 1, 255, 255, 255, 255);
  set(image, 3, 1, 0, 0, 0, 0);
  const Image small = box_downscale(image, 2);
  ASSERT_EQ(small.width, 2);
  ASSERT_EQ(small.height, 1);
  EXPECT_EQ(small.rgba, (std::vector<std::uint8_t>{100, 35, 25, 255, 255, 255, 255, 128}));
  EXPECT_EQ(box_downscale(image, 4).rgba, image.rgba);  // already small enough
}

TEST(SmallPng, SmallPngShrinksAPngToItsLargestSide) {
  Image image = make(256, 128);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      set(image, x, y, x < 128 ? 255 : 0, 0, y < 64 ? 255 : 0, 255);
  const auto png = encode_png(image);
  ASSERT_TRUE(png);
  const auto small = small_png(std::string(png.value().begin(), png.value().end()), 160);
  ASSERT_TRUE(small) << small.error().message;
  const Image back = decode(small.value());
  EXPECT_EQ(back.width, 160);
  EXPECT_EQ(back.height, 80);
  const std::uint8_t* corner = back.pixel(0, 0);
  EXPECT_EQ(std::vector<std::uint8_t>(corner, corner + 4),
            (std::vector<std::uint8_t>{255, 0, 255, 255}));
  EXPECT_FALSE(small_png("not a png", 160));
}

TEST(SmallPng, MalformedPaletteImagesAreRefused) {
  IndexedImage bad{2, 1, {0, 0, 0, 255}, {0, 1}};  // index 1 past a one-entry palette
  const auto png = encode_indexed_png(bad);
  ASSERT_FALSE(png);
  EXPECT_EQ(png.error().code, ErrorCode::image_encode);
  EXPECT_FALSE(encode_indexed_png(IndexedImage{0, 0, {0, 0, 0, 255}, {}}));
}

TEST(SmallPng, DataUrlIsBase64Png) {
  EXPECT_EQ(png_data_url("\x89PNG"), "data:image/png;base64,iVBORw==");
}

}  // namespace
}  // namespace shadepipe::server
