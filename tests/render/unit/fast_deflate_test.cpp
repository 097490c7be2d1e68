// The fast PNG level (kPngFast, image/fast_deflate.cpp) and every other level, checked by
// two independent decoders: libpng (decode_png) must give back the pixels, and zlib's
// inflate of the IDAT stream must give back exactly the filtered scanlines (computed here
// by a plain reference filter; for the fast level's own per-row choice, undone here by the
// PNG definitions), so a stream that libpng would read but that carries wrong bytes, or a
// zlib stream with a bad Adler-32, fails. Images: noise, flat, gradients, runs
// around the 258-byte match limit, odd sizes (1 x 1, 1 x N, N x 1), with and without alpha,
// and real renders of the reference renderer.
#include <shadepipe/png.hpp>
#include <shadepipe/reference.hpp>
#include <shadepipe/scene.hpp>

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "image/fast_deflate.hpp"

namespace shadepipe {
namespace {

using Bytes = std::vector<std::uint8_t>;

/// zlib's inflate of a whole zlib stream whose output is `expected_size` bytes; empty with a
/// test failure when zlib rejects it or it holds more or fewer bytes.
Bytes inflate_all(const std::uint8_t* data, std::size_t size, std::size_t expected_size) {
  Bytes out(expected_size + 1);
  uLongf out_size = static_cast<uLongf>(out.size());
  const int rc = uncompress(out.data(), &out_size, data, static_cast<uLong>(size));
  EXPECT_EQ(rc, Z_OK) << "zlib's uncompress returned " << rc;
  if (rc != Z_OK) return {};
  out.resize(out_size);
  return out;
}

std::uint32_t get_u32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3];
}

/// The IDAT chunks' data of a PNG, concatenated: the zlib stream.
Bytes idat_stream(const Bytes& png) {
  Bytes z;
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::size_t length = get_u32(&png[at]);
    if (std::memcmp(&png[at + 4], "IDAT", 4) == 0)
      z.insert(z.end(), png.begin() + static_cast<std::ptrdiff_t>(at + 8),
               png.begin() + static_cast<std::ptrdiff_t>(at + 8 + length));
    at += 12 + length;
  }
  return z;
}

/// The filtered scanlines the writer must have compressed, by the definition of the PNG
/// filters (none or up), one pixel of `channels` bytes at a time.
Bytes reference_filtered(const Image& image, PngFilter filter, bool rgb) {
  const std::size_t channels = rgb ? 3 : 4;
  const auto w = static_cast<std::size_t>(image.width);
  Bytes out;
  for (int y = 0; y < image.height; ++y) {
    out.push_back(filter == PngFilter::up ? 2 : 0);
    for (std::size_t x = 0; x < w; ++x)
      for (std::size_t c = 0; c < channels; ++c) {
        const std::size_t i = (static_cast<std::size_t>(y) * w + x) * 4 + c;
        const int above = (filter == PngFilter::up && y > 0) ? image.rgba[i - w * 4] : 0;
        out.push_back(static_cast<std::uint8_t>(image.rgba[i] - above));
      }
  }
  return out;
}

/// The pixels (3 or 4 bytes each) of inflated scanlines, each row's filter undone by the PNG
/// definitions (PNG 9.2-9.4); empty with a test failure on a filter type above 4.
Bytes unfilter(const Bytes& filtered, int w, int h, std::size_t channels) {
  const std::size_t row = static_cast<std::size_t>(w) * channels;
  Bytes out(row * static_cast<std::size_t>(h));
  if (filtered.size() != (row + 1) * static_cast<std::size_t>(h)) {
    ADD_FAILURE() << "scanlines of " << filtered.size() << " bytes";
    return {};
  }
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y) {
    const std::uint8_t type = filtered[y * (row + 1)];
    if (type > 4) {
      ADD_FAILURE() << "row " << y << " has filter type " << int{type};
      return {};
    }
    for (std::size_t i = 0; i < row; ++i) {
      const int a = i >= channels ? out[y * row + i - channels] : 0;
      const int b = y > 0 ? out[(y - 1) * row + i] : 0;
      const int c = (i >= channels && y > 0) ? out[(y - 1) * row + i - channels] : 0;
      const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
      const int predictor[5] = {0, a, b, (a + b) / 2,
                                (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c)};
      out[y * row + i] =
          static_cast<std::uint8_t>(filtered[y * (row + 1) + 1 + i] + predictor[type]);
    }
  }
  return out;
}

/// The image's pixels as the PNG stores them: RGB (alpha dropped) or RGBA.
Bytes stored_pixels(const Image& image, bool rgb) {
  if (!rgb) return image.rgba;
  Bytes out;
  for (std::size_t i = 0; i < image.rgba.size(); i += 4)
    out.insert(out.end(), image.rgba.begin() + static_cast<std::ptrdiff_t>(i),
               image.rgba.begin() + static_cast<std::ptrdiff_t>(i + 3));
  return out;
}

Image noise(int w, int h, std::uint32_t seed, bool opaque) {
  std::mt19937 rng(seed);
  Image image{w, h, Bytes(std::size_t(w) * h * 4)};
  for (auto& b : image.rgba) b = static_cast<std::uint8_t>(rng());
  if (opaque)
    for (std::size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
  return image;
}

Image flat(int w, int h, std::uint8_t v, std::uint8_t alpha) {
  Image image{w, h, Bytes(std::size_t(w) * h * 4, v)};
  for (std::size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = alpha;
  return image;
}

Image gradient(int w, int h, bool opaque) {
  Image image{w, h, Bytes(std::size_t(w) * h * 4)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = image.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(x);
      p[1] = static_cast<std::uint8_t>(y / 3);
      p[2] = static_cast<std::uint8_t>(x < w / 2 ? 0 : 200);  // a run, then a step
      p[3] = opaque ? 255 : static_cast<std::uint8_t>(255 - x % 7);
    }
  return image;
}

/// A sphere of the reference renderer, on an opaque or a translucent background.
Image render(int size, bool translucent) {
  Scene s = default_scene();
  s.width = s.height = size;
  if (translucent) s.background = {0.1, 0.2, 0.3, 0.5};
  ReferenceOptions options;
  options.supersample = 1;
  options.threads = 1;
  auto image = render_reference(s, options);
  EXPECT_TRUE(image.ok()) << (image.ok() ? "" : image.error().message);
  return image.ok() ? quantize(*image) : Image{};
}

struct Named {
  std::string name;
  Image image;
};

std::vector<Named> images() {
  std::vector<Named> v;
  std::uint32_t seed = 7;
  for (const auto& [w, h] : {std::pair{1, 1}, {1, 97}, {97, 1}, {13, 5}, {300, 2}}) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    v.push_back({"noise " + size, noise(w, h, seed++, false)});
    v.push_back({"opaque noise " + size, noise(w, h, seed++, true)});
    v.push_back({"flat " + size, flat(w, h, 0, 255)});
    v.push_back({"translucent flat " + size, flat(w, h, 77, 3)});
    v.push_back({"gradient " + size, gradient(w, h, true)});
    v.push_back({"translucent gradient " + size, gradient(w, h, false)});
  }
  v.push_back({"gradient 333x77", gradient(333, 77, true)});
  v.push_back({"flat 600x40", flat(600, 40, 9, 255)});
  v.push_back({"render 96", render(96, false)});
  v.push_back({"translucent render 64", render(64, true)});
  return v;
}

std::string level_name(int level) {
  return level == kPngFast ? "fast" : std::to_string(level);
}

TEST(PngLevels, EveryLevelDecodesWithLibpngAndInflatesToTheFilteredRows) {
  std::vector<int> levels = {kPngFast};
  for (int level = 0; level <= 12; ++level) levels.push_back(level);
  for (const auto& [name, image] : images()) {
    ASSERT_FALSE(image.rgba.empty()) << name;
    for (const int level : levels)
      for (const PngFilter filter : {PngFilter::up, PngFilter::none})
        for (const bool allow_rgb : {true, false}) {
          const std::string what = name + ", level " + level_name(level) + ", filter " +
                                   (filter == PngFilter::up ? "up" : "none") +
                                   (allow_rgb ? "" : ", no RGB");
          PngOptions options;
          options.compression = level;
          options.filter = filter;
          options.allow_rgb = allow_rgb;
          auto png = encode_png(image, options);
          ASSERT_TRUE(png.ok()) << what << ": " << png.error().message;
          auto decoded = decode_png(*png);
          ASSERT_TRUE(decoded.ok()) << what << ": " << decoded.error().message;
          EXPECT_EQ(decoded->rgba, image.rgba) << what;
          const bool rgb = allow_rgb && image.opaque();
          const Bytes expected = reference_filtered(image, filter, rgb);
          const Bytes z = idat_stream(*png);
          EXPECT_EQ(inflate_all(z.data(), z.size(), expected.size()), expected) << what;
        }
  }
}

TEST(PngLevels, FastLevelsOwnFiltersDecodeAndUnfilterToThePixels) {
  // The per-row choice (adaptive) and Paeth on every row: libpng reads the file back, and
  // the inflated scanlines, unfiltered by the PNG definitions, are the pixels.
  for (const auto& [name, image] : images())
    for (const PngFilter filter : {PngFilter::adaptive, PngFilter::paeth})
      for (const bool allow_rgb : {true, false}) {
        const std::string what = name + (filter == PngFilter::paeth ? ", paeth" : ", adaptive") +
                                 (allow_rgb ? "" : ", no RGB");
        PngOptions options;
        options.compression = kPngFast;
        options.filter = filter;
        options.allow_rgb = allow_rgb;
        auto png = encode_png(image, options);
        ASSERT_TRUE(png.ok()) << what << ": " << png.error().message;
        auto decoded = decode_png(*png);
        ASSERT_TRUE(decoded.ok()) << what << ": " << decoded.error().message;
        EXPECT_EQ(decoded->rgba, image.rgba) << what;
        const bool rgb = allow_rgb && image.opaque();
        const std::size_t channels = rgb ? 3 : 4;
        const std::size_t scanlines = (static_cast<std::size_t>(image.width) * channels + 1) *
                                      static_cast<std::size_t>(image.height);
        const Bytes z = idat_stream(*png);
        const Bytes filtered = inflate_all(z.data(), z.size(), scanlines);
        EXPECT_EQ(unfilter(filtered, image.width, image.height, channels),
                  stored_pixels(image, rgb))
            << what;
        if (filter == PngFilter::paeth) {
          for (std::size_t y = 0; y < filtered.size(); y += scanlines / image.height) {
            EXPECT_EQ(filtered[y], 4) << what << ": every row Paeth";
          }
        }
      }
}

TEST(PngLevels, FastLevelChoosesFiltersPerRow) {
  // A render: black rows (None, continuing the zero run), the sphere's rows (a predictor).
  const Image image = render(96, false);
  PngOptions options;
  options.compression = kPngFast;
  options.filter = PngFilter::adaptive;
  auto png = encode_png(image, options);
  ASSERT_TRUE(png.ok());
  const Bytes z = idat_stream(*png);
  const Bytes filtered = inflate_all(z.data(), z.size(), (96 * 3 + 1) * 96);
  std::set<int> types;
  for (std::size_t y = 0; y < filtered.size(); y += 96 * 3 + 1) types.insert(filtered[y]);
  EXPECT_GE(types.size(), 2u);
  EXPECT_EQ(types.count(0), 1u) << "the black rows stay None";
}

TEST(PngLevels, FastIsTheDefault) {
  // Issue 17: the fast level with its own per-row filter is the default; a libdeflate level
  // without a filter keeps the Up filter it always had.
  EXPECT_EQ(PngOptions{}.compression, kPngFast);
  EXPECT_EQ(PngOptions{}.filter, PngFilter::automatic);
  const Image image = render(96, false);
  PngOptions fast, one, one_up;
  fast.compression = kPngFast;
  fast.filter = PngFilter::adaptive;
  one.compression = 1;
  one_up.compression = 1;
  one_up.filter = PngFilter::up;
  EXPECT_EQ(*encode_png(image), *encode_png(image, fast));
  EXPECT_EQ(*encode_png(image, one), *encode_png(image, one_up));
  EXPECT_NE(*encode_png(image), *encode_png(image, one));
}

TEST(PngLevels, FastLevelIsSmallerThanStoredOnRenders) {
  const Image image = render(96, false);
  PngOptions stored, fast;
  stored.compression = 0;
  fast.compression = kPngFast;
  const auto a = encode_png(image, stored), b = encode_png(image, fast);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT(b->size() * 4, a->size());  // a black background and a smooth sphere
}

TEST(PngLevels, FastLevelsTwoSegmentsAreTheSameOnOneThreadOrTwo) {
  // From 256 KiB of scanlines the fast level writes two segments, the first ending in a sync
  // flush, which a second thread may write: the bytes do not depend on it, libpng reads them
  // and zlib inflates them to the filtered rows (the Up filter's, computed here).
  for (const auto& [name, image] :
       {Named{"gradient 400x300", gradient(400, 300, true)},
        Named{"translucent gradient 300x300", gradient(300, 300, false)},
        Named{"noise 300x301", noise(300, 301, 9, true)}}) {
    for (const PngFilter filter : {PngFilter::automatic, PngFilter::up}) {
      PngOptions one, two;
      one.filter = two.filter = filter;
      one.parallel = false;
      two.parallel = true;
      const auto a = encode_png(image, one), b = encode_png(image, two);
      ASSERT_TRUE(a.ok() && b.ok()) << name;
      EXPECT_EQ(*a, *b) << name;
      auto decoded = decode_png(*b);
      ASSERT_TRUE(decoded.ok()) << name << ": " << decoded.error().message;
      EXPECT_EQ(decoded->rgba, image.rgba) << name;
      const bool rgb = image.opaque();
      const std::size_t channels = rgb ? 3 : 4;
      const auto w = static_cast<std::size_t>(image.width);
      const auto h = static_cast<std::size_t>(image.height);
      ASSERT_GT(fast_deflate::split_row(h, h * (w * channels + 1)), 0u) << name;
      const Bytes z = idat_stream(*b);
      const Bytes rows = inflate_all(z.data(), z.size(), h * (w * channels + 1));
      if (filter == PngFilter::up) {
        EXPECT_EQ(rows, reference_filtered(image, filter, rgb)) << name;
      }
      EXPECT_EQ(unfilter(rows, image.width, image.height, channels), stored_pixels(image, rgb))
          << name;
    }
  }
}

/// fast_deflate::compress on its own, with pixels of 3 bytes: the stream inflates to exactly
/// the input.
void expect_round_trip(const Bytes& in, const std::string& what) {
  fast_deflate::Workspace work;
  Bytes out(fast_deflate::bound(in.size()));
  const std::size_t n = fast_deflate::compress(in.data(), in.size(), 3, out.data(), work);
  ASSERT_LE(n, out.size()) << what;
  EXPECT_EQ(inflate_all(out.data(), n, in.size()), in) << what;
}

TEST(FastDeflate, RunsOfEveryLengthAroundTheMatchLimits) {
  // Runs of 1..600 bytes (258 is one match, 259 and 260 must not leave a match below 3),
  // starting at every offset within a word, between literals and at the very end.
  for (std::size_t offset = 0; offset < 9; ++offset) {
    for (std::size_t run = 1; run <= 600; run += (run < 20 || (run > 250 && run < 270)) ? 1 : 37) {
      Bytes in;
      for (std::size_t i = 0; i < offset; ++i) in.push_back(static_cast<std::uint8_t>(i * 37 + 1));
      in.insert(in.end(), run, 0xab);
      const std::string what = "offset " + std::to_string(offset) + ", run " + std::to_string(run);
      expect_round_trip(in, what + ", at the end");
      in.push_back(0x11);
      in.push_back(0x12);
      expect_round_trip(in, what + ", then literals");
    }
  }
}

TEST(FastDeflate, MatchesAtBothDistancesAndPatternsNeitherFinds) {
  // A pattern repeating every 3 bytes (the pixel distance), and every 50 and 51 (which no
  // match reaches), mixed with runs, and repeats longer than 258.
  std::mt19937 rng(11);
  for (const std::size_t period : {std::size_t{3}, std::size_t{50}, std::size_t{51}}) {
    Bytes in;
    for (std::size_t i = 0; i < period; ++i) in.push_back(static_cast<std::uint8_t>(rng()));
    for (int part = 0; part < 40; ++part) {
      const std::size_t copy = 1 + rng() % 700;
      for (std::size_t i = 0; i < copy; ++i) in.push_back(in[in.size() - period]);
      if (part % 3 == 0) in.insert(in.end(), rng() % 20, static_cast<std::uint8_t>(rng()));
      for (std::size_t i = 0, k = rng() % 9; i < k; ++i)
        in.push_back(static_cast<std::uint8_t>(rng()));
    }
    expect_round_trip(in, "period " + std::to_string(period));
  }
}

TEST(FastDeflate, BlocksOfTheirOwnCodeEndWhereAMatchEnds) {
  // Noise around each 64 KiB block boundary, with a run that crosses it, ends on it or
  // starts on it; the blocks' codes differ (noise, then a few values).
  std::mt19937 rng(5);
  for (const std::ptrdiff_t shift : {-700, -20, -1, 0, 1, 300}) {
    Bytes in(150000);
    for (auto& b : in) b = static_cast<std::uint8_t>(rng());
    for (std::size_t i = 70000; i < in.size(); ++i) in[i] = static_cast<std::uint8_t>(rng() % 3);
    for (const std::size_t boundary : {std::size_t{65536}, std::size_t{131072}})
      std::fill_n(in.begin() + static_cast<std::ptrdiff_t>(boundary) + shift, 500, 0);
    expect_round_trip(in, "run shifted by " + std::to_string(shift));
  }
}

TEST(FastDeflate, TinyAndSkewedInputs) {
  expect_round_trip({}, "empty");
  for (std::size_t n = 1; n <= 20; ++n) {
    expect_round_trip(Bytes(n, 0), std::to_string(n) + " zeros");
    Bytes counting(n);
    for (std::size_t i = 0; i < n; ++i) counting[i] = static_cast<std::uint8_t>(i);
    expect_round_trip(counting, std::to_string(n) + " distinct bytes");
  }
  // Every byte value, with counts from 1 to millions: the 12-bit limit on the code must hold
  // on a very skewed histogram.
  Bytes skewed;
  std::mt19937 rng(3);
  for (int v = 0; v < 256; ++v) skewed.push_back(static_cast<std::uint8_t>(v));
  for (int i = 0; i < 200000; ++i) {
    const unsigned r = rng();
    skewed.push_back(static_cast<std::uint8_t>((r & 0xff) < 250 ? 0 : (r & 1 ? 1 : r >> 24)));
  }
  expect_round_trip(skewed, "skewed");
}

TEST(FastDeflate, EveryInstructionSetWritesTheSameBytes) {
  // A file must not depend on the CPU that wrote it: plain bytes, SSE2 and (where this CPU has
  // it) AVX2 give the same stream for every filter, as RGB and RGBA, at widths around each
  // register's size and on renders, whose residuals are mostly 0, 1 and 255.
  using fast_deflate::Kernels;
  std::vector<const Kernels*> sets = {&fast_deflate::portable_kernels(),
                                      &fast_deflate::baseline_kernels()};
  if (const Kernels* avx2 = fast_deflate::avx2_kernels()) sets.push_back(avx2);
  std::vector<Named> all = images();
  for (int w = 1; w <= 40; ++w)
    all.push_back({"noise " + std::to_string(w) + "x3", noise(w, 3, 100 + w, true)});
  all.push_back({"render 200", render(200, false)});
  all.push_back({"gradient 400x300 (two segments)", gradient(400, 300, true)});
  for (const auto& [name, image] : all) {
    const auto w = static_cast<std::size_t>(image.width),
               h = static_cast<std::size_t>(image.height);
    for (const std::size_t bpp : {std::size_t{3}, std::size_t{4}})
      for (const auto filter : {fast_deflate::RowFilter::none, fast_deflate::RowFilter::up,
                                fast_deflate::RowFilter::paeth, fast_deflate::RowFilter::choose}) {
        const std::size_t scanlines = h * (w * bpp + 1);
        Bytes first;
        for (const Kernels* set : sets) {
          fast_deflate::Workspace work;
          work.kernels = set;
          Bytes out(fast_deflate::bound(scanlines));
          out.resize(
              fast_deflate::compress_image(image.rgba.data(), w, h, bpp, filter, out.data(), work));
          const std::string what = name + ", " + std::to_string(bpp) + " bytes a pixel, filter " +
                                   std::to_string(static_cast<int>(filter)) + ", " + set->name;
          if (set == sets.front()) {
            EXPECT_EQ(inflate_all(out.data(), out.size(), scanlines).size(), scanlines) << what;
            first = out;
          } else {
            EXPECT_EQ(out, first) << what;
          }
        }
      }
  }
  EXPECT_EQ(&fast_deflate::best_kernels(), sets.back());
}

}  // namespace
}  // namespace shadepipe
