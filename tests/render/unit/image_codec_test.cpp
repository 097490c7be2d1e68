// The OpenImageIO module (shadepipe/image_codec.hpp): round trips of each format and channel
// layout, hostile files answered with typed errors, and the float comparison. Skips with a
// message in a build without OpenImageIO, where loading must fail with unsupported_format.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>

#include <shadepipe/compare.hpp>
#include <shadepipe/image_codec.hpp>
#include <shadepipe/png.hpp>

namespace shadepipe {
namespace {

std::shared_ptr<const ImageCodec> codec_or_skip() {
  auto codec = ImageCodec::load(ImageFormat::exr);
  if (!codec) {
    EXPECT_EQ(codec.error().code, ErrorCode::unsupported_format);
    EXPECT_FALSE(image_codec_built()) << codec.error().message;
    return nullptr;
  }
  return codec.value();
}

#define CODEC_OR_SKIP(var)                                                                \
  const auto var = codec_or_skip();                                                       \
  if (!var) GTEST_SKIP() << "this build has no OpenImageIO module (SHADEPIPE_WITH_OIIO)"; \
  static_assert(true)

/// A 6x4 image whose values are exact in half: multiples of 1/8 from -1 to 40, alpha in [0, 1].
FloatImage sample_image() {
  FloatImage f{6, 4, std::vector<double>(6 * 4 * 4)};
  for (std::size_t i = 0; i < f.rgba.size(); ++i)
    f.rgba[i] = i % 4 == 3 ? double(i % 9) / 8.0 : double(int(i * 37 % 329) - 8) / 8.0;
  return f;
}

TEST(ImageCodec, NamesAndSignatures) {
  EXPECT_EQ(mime_type(ImageFormat::exr), "image/x-exr");
  EXPECT_EQ(mime_type(ImageFormat::tiff), "image/tiff");
  const std::uint8_t exr[] = {0x76, 0x2f, 0x31, 0x01, 2};
  const std::uint8_t jpeg[] = {0xff, 0xd8, 0xff, 0xe0};
  const std::uint8_t tiff[] = {'M', 'M', 0, 42};
  const std::uint8_t other[] = {'G', 'I', 'F', '8'};
  EXPECT_EQ(sniff_image_format(exr), ImageFormat::exr);
  EXPECT_EQ(sniff_image_format(jpeg), ImageFormat::jpeg);
  EXPECT_EQ(sniff_image_format(tiff), ImageFormat::tiff);
  EXPECT_EQ(sniff_image_format(other), std::nullopt);
}

TEST(ImageCodec, ExrHalfAndFloatRoundTripsKeepValuesAboveOne) {
  CODEC_OR_SKIP(codec);
  const FloatImage f = sample_image();
  for (const bool as_float : {false, true}) {
    auto bytes = codec->encode(f, ImageFormat::exr, as_float);
    ASSERT_TRUE(bytes) << bytes.error().message;
    ASSERT_EQ(sniff_image_format(bytes.value()), ImageFormat::exr);
    auto back = codec->decode(bytes.value());
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->width, 6);
    EXPECT_EQ(back->height, 4);
    EXPECT_EQ(back->channels, 4);
    EXPECT_TRUE(back->is_float);
    EXPECT_EQ(back->bits, as_float ? 32 : 16);
    for (std::size_t i = 0; i < f.rgba.size(); ++i)
      ASSERT_EQ(back->rgba[i], static_cast<float>(f.rgba[i])) << "value " << i;
  }
  // Float keeps what half cannot: 1 + 2^-20, 1e6 + 0.5.
  FloatImage fine{1, 1, {1.0 + std::ldexp(1.0, -20), 1e6 + 0.5, 3.25, 1.0}};
  auto full = codec->decode(codec->encode(fine, ImageFormat::exr, true).value());
  ASSERT_TRUE(full);
  EXPECT_EQ(full->rgba[0], static_cast<float>(fine.rgba[0]));
  EXPECT_EQ(full->rgba[1], 1e6f + 0.5f);
}

TEST(ImageCodec, ExrDepthChannelIsFloatWithInfinityForTheBackground) {
  CODEC_OR_SKIP(codec);
  const FloatImage f = sample_image();
  std::vector<float> depth(24);
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = 3.0f + std::ldexp(1.0f, -20) * float(i);
  depth[5] = std::numeric_limits<float>::infinity();
  auto bytes = codec->encode(f, ImageFormat::exr, false, &depth);
  ASSERT_TRUE(bytes) << bytes.error().message;
  auto back = codec->decode(bytes.value());
  ASSERT_TRUE(back);
  EXPECT_EQ(back->channels, 5);  // R, G, B, A, Z: the colour stays RGBA
  EXPECT_EQ(back->rgba[0], static_cast<float>(f.rgba[0]));
  // The Z channel itself, read through a float TIFF would need another API: check that the
  // file names it and that half colour did not make it half (a half Z would be 2 bytes).
  const std::string text(bytes->begin(), bytes->end());
  EXPECT_NE(text.find(std::string("Z\0\2\0\0\0", 6)), std::string::npos) << "Z as FLOAT (2)";
  EXPECT_NE(text.find(std::string("R\0\1\0\0\0", 6)), std::string::npos) << "R as HALF (1)";
  auto png = codec->encode(f, ImageFormat::tiff, false, &depth);
  ASSERT_FALSE(png);
  EXPECT_EQ(png.error().code, ErrorCode::image_encode);
}

TEST(ImageCodec, Tiff16BitClampsAndRounds) {
  CODEC_OR_SKIP(codec);
  FloatImage f{2, 1, {0.5, 1.0 / 3.0, 2.0, 1.0, -1.0, 0.25, 1.0, 0.75}};
  auto bytes = codec->encode(f, ImageFormat::tiff);
  ASSERT_TRUE(bytes) << bytes.error().message;
  ASSERT_EQ(sniff_image_format(bytes.value()), ImageFormat::tiff);
  auto back = codec->decode(bytes.value());
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->bits, 16);
  EXPECT_FALSE(back->is_float);
  const double expected[] = {32768 / 65535.0, 21845 / 65535.0, 1, 1, 0, 16384 / 65535.0, 1,
                             49151 / 65535.0};
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(back->rgba[i], expected[i], 1e-7) << i;
  // Alpha stays unassociated: colour 0.5 under alpha 1, 0.25 under alpha 0.75 come back as
  // written, not multiplied.
  EXPECT_NEAR(back->rgba[5], 0.25, 1e-4);
}

TEST(ImageCodec, ReadsPngAndKeepsStraightAlpha) {
  CODEC_OR_SKIP(codec);
  Image image{2, 1, {200, 100, 50, 128, 10, 20, 30, 0}};
  auto png = encode_png(image);
  ASSERT_TRUE(png);
  auto back = codec->decode(png.value());
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->format, ImageFormat::png);
  EXPECT_NEAR(back->rgba[0], 200.0 / 255.0, 1e-6);  // not premultiplied by 128/255
  EXPECT_NEAR(back->rgba[3], 128.0 / 255.0, 1e-6);
  EXPECT_NEAR(back->rgba[4], 10.0 / 255.0, 1e-6);  // colour under alpha 0 kept
}

/// The EXR header's dataWindow (box2i: xmin, ymin, xmax, ymax) set to `xmax`, `ymax`.
std::vector<std::uint8_t> with_data_window(std::vector<std::uint8_t> exr, std::int32_t xmax,
                                           std::int32_t ymax) {
  const std::string key("dataWindow\0box2i\0", 17);
  const std::string text(exr.begin(), exr.end());
  const std::size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  if (at == std::string::npos) return exr;
  const std::size_t box = at + key.size() + 4;  // past the attribute's size
  std::memcpy(&exr[box + 8], &xmax, 4);
  std::memcpy(&exr[box + 12], &ymax, 4);
  return exr;
}

/// The EXR with the attribute `key` (its name and type, each ended by its NUL) declaring a
/// size of `size` bytes.
std::vector<std::uint8_t> with_attribute_size(std::vector<std::uint8_t> exr, const std::string& key,
                                              std::uint32_t size) {
  const std::string text(exr.begin(), exr.end());
  const std::size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  if (at == std::string::npos) return exr;
  std::memcpy(&exr[at + key.size()], &size, 4);
  return exr;
}

/// A little-endian TIFF with its ImageWidth tag set to `width` (as a LONG).
std::vector<std::uint8_t> with_tiff_width(std::vector<std::uint8_t> tiff, std::uint32_t width) {
  const auto u16 = [&](std::size_t at) { return std::uint16_t(tiff[at] | tiff[at + 1] << 8); };
  std::uint32_t ifd = 0;
  std::memcpy(&ifd, &tiff[4], 4);
  for (std::size_t k = 0, n = u16(ifd); k < n; ++k) {
    const std::size_t entry = ifd + 2 + 12 * k;
    if (u16(entry) != 256) continue;
    const std::uint16_t kind = 4;
    const std::uint32_t count = 1;
    std::memcpy(&tiff[entry + 2], &kind, 2);
    std::memcpy(&tiff[entry + 4], &count, 4);
    std::memcpy(&tiff[entry + 8], &width, 4);
  }
  return tiff;
}

TEST(ImageCodec, HostileFilesFailWithTypedErrors) {
  CODEC_OR_SKIP(codec);
  const FloatImage f = sample_image();
  const auto exr = codec->encode(f, ImageFormat::exr).value();
  const auto tiff = codec->encode(f, ImageFormat::tiff).value();

  // Truncated: the header survives, the pixels do not.
  for (const auto* file : {&exr, &tiff}) {
    const std::vector<std::uint8_t> cut(file->begin(), file->begin() + file->size() / 2);
    auto r = codec->decode(cut);
    ASSERT_FALSE(r) << "half a file decoded";
    EXPECT_EQ(r.error().code, ErrorCode::image_decode) << r.error().message;
  }
  // EXR headers declaring 2^20 x 2^20 and 2^30 x 2^30 pixels: the data window is checked
  // against the caller's limit before OpenEXR sizes its offset table from it.
  for (const std::int32_t side : {1 << 20, 1 << 30}) {
    auto huge = codec->decode(with_data_window(exr, side - 1, side - 1));
    ASSERT_FALSE(huge);
    EXPECT_EQ(huge.error().code, ErrorCode::limit_exceeded) << huge.error().message;
    EXPECT_NE(huge.error().message.find("data window"), std::string::npos) << huge.error().message;
  }
  // An attribute declaring 1.7 GB in a file of a few hundred bytes (a fuzzer's find: OpenEXR
  // allocates the declared size before reading it). Refused before OpenEXR sees the file.
  {
    auto r = codec->decode(
        with_attribute_size(exr, std::string("compression\0compression\0", 24), 1768685825));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::image_decode) << r.error().message;
    EXPECT_NE(r.error().message.find("EXR attribute \"compression\" declares 1768685825 bytes"),
              std::string::npos)
        << r.error().message;
  }
  // A float attribute declaring 8 bytes: OpenEXR would read 4 and parse the rest of the
  // header out of step, so the walk refuses it.
  {
    auto r =
        codec->decode(with_attribute_size(exr, std::string("pixelAspectRatio\0float\0", 23), 8));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::image_decode) << r.error().message;
    EXPECT_NE(r.error().message.find("\"pixelAspectRatio\" is 8 bytes, but a float is 4"),
              std::string::npos)
        << r.error().message;
  }
  // A line offset table pointing before the file (a fuzzer's find: OpenImageIO's memory
  // reader copied from before its buffer; the sanitizer build's unit tier catches a regression).
  // The sample image is one zip block, so the table is one offset: the byte after itself.
  {
    std::vector<std::uint8_t> bad = exr;
    bool patched = false;
    for (std::size_t at = 8; at + 8 <= bad.size() && !patched; ++at) {
      std::uint64_t v = 0;
      std::memcpy(&v, &bad[at], 8);
      if (v != at + 8) continue;
      const std::int64_t before = -2;  // the chunk header's 4-byte reads then start 2 before
      std::memcpy(&bad[at], &before, 8);
      patched = true;
    }
    ASSERT_TRUE(patched) << "no offset table found in our own EXR";
    auto r = codec->decode(bad);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::image_decode) << r.error().message;
  }
  // A header that stops in the middle of an attribute's name.
  {
    const std::vector<std::uint8_t> cut(exr.begin(), exr.begin() + 14);
    auto r = codec->decode(cut);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::image_decode) << r.error().message;
  }
  // A TIFF declaring 2^31 - 1 columns: OpenImageIO's own size limit refuses it at open.
  auto absurd = codec->decode(with_tiff_width(tiff, 0x7fffffff));
  ASSERT_FALSE(absurd);
  EXPECT_EQ(absurd.error().code, ErrorCode::image_decode) << absurd.error().message;
  // One declaring 2^20 columns: its header reads, and the caller's limit refuses it before
  // any strip is decoded.
  DecodeLimits million;
  million.max_pixels = std::uint64_t{1} << 20;
  auto wide = codec->decode(with_tiff_width(tiff, 1u << 20), million);
  ASSERT_FALSE(wide);
  EXPECT_EQ(wide.error().code, ErrorCode::limit_exceeded) << wide.error().message;
  EXPECT_NE(wide.error().message.find("1048576x4"), std::string::npos) << wide.error().message;
  // An inverted window (xmax < xmin).
  auto inverted = codec->decode(with_data_window(exr, -5, 3));
  ASSERT_FALSE(inverted);
  EXPECT_EQ(inverted.error().code, ErrorCode::image_decode) << inverted.error().message;
  // The caller's own limits: pixels, decoded bytes, file bytes.
  DecodeLimits small;
  small.max_pixels = 23;
  EXPECT_EQ(codec->decode(exr, small).error().code, ErrorCode::limit_exceeded);
  small = DecodeLimits{};
  small.max_bytes = 24 * 16 - 1;
  EXPECT_EQ(codec->decode(tiff, small).error().code, ErrorCode::limit_exceeded);
  small = DecodeLimits{};
  small.max_file_bytes = tiff.size() - 1;
  EXPECT_EQ(codec->decode(tiff, small).error().code, ErrorCode::limit_exceeded);
  // Signatures alone, and bytes of no format at all.
  const std::uint8_t magic_only[] = {0x76, 0x2f, 0x31, 0x01, 0xff, 0xff, 0xff, 0xff};
  EXPECT_EQ(codec->decode(magic_only).error().code, ErrorCode::image_decode);
  const std::uint8_t jpeg_start[] = {0xff, 0xd8, 0xff, 0xe0, 0x00, 0x10, 'J', 'F', 'I', 'F'};
  EXPECT_EQ(codec->decode(jpeg_start).error().code, ErrorCode::image_decode);
  const std::uint8_t gif[] = {'G', 'I', 'F', '8', '9', 'a'};
  auto other = codec->decode(gif);
  EXPECT_EQ(other.error().code, ErrorCode::image_decode);
  EXPECT_NE(other.error().message.find("not a PNG, EXR, TIFF or JPEG"), std::string::npos);
}

TEST(FloatCompare, ComparesInTheImagesOwnUnits) {
  FloatImage a{2, 1, {3.0, 0.0, 0.0, 1.0, 0.25, 0.25, 0.25, 1.0}};
  FloatImage b = a;
  b.rgba[0] = 3.5;          // 0.5 above 1: not clamped away
  b.rgba[5] = 0.25 + 1e-3;  // a small difference
  CompareOptions o;
  o.fail = 0.1;
  o.warn = 1e-4;
  auto r = compare_images(a, b, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_DOUBLE_EQ(r->max_error, 0.5);
  EXPECT_EQ(r->max_x, 0);
  EXPECT_EQ(r->max_channel, 0);
  EXPECT_EQ(r->fail_pixels, 1u);
  EXPECT_EQ(r->warn_pixels, 2u);
  EXPECT_DOUBLE_EQ(r->channel[0].mean, 0.25);
  EXPECT_EQ(r->verdict, Verdict::fail);
  // NaN against a number fails at any threshold; NaN against NaN is no difference.
  b = a;
  b.rgba[1] = std::nan("");
  o.fail = o.warn = 1e30;
  r = compare_images(a, b, o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->fail_pixels, 1u);
  a.rgba[1] = std::nan("");
  r = compare_images(a, b);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->verdict, Verdict::pass);
}

}  // namespace
}  // namespace shadepipe
