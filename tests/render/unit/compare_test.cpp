// compare_images: every metric on tiny images against values worked out by hand, idiff's
// verdict rules at their boundaries, the shift-tolerant mode on a moved edge and on a missing
// feature, and the heatmap's colours.
#include <gtest/gtest.h>

#include <shadepipe/compare.hpp>

#include <cmath>
#include <initializer_list>
#include <limits>

namespace shadepipe {
namespace {

/// A width x 1 image from RGBA quadruples.
Image row(std::initializer_list<std::array<int, 4>> pixels) {
  Image image{static_cast<int>(pixels.size()), 1, {}};
  for (const auto& p : pixels)
    for (int v : p) image.rgba.push_back(static_cast<std::uint8_t>(v));
  return image;
}

/// A row of opaque grey pixels.
Image grey_row(std::initializer_list<int> values) {
  Image image{static_cast<int>(values.size()), 1, {}};
  for (int v : values)
    for (int c = 0; c < 4; ++c) image.rgba.push_back(static_cast<std::uint8_t>(c == 3 ? 255 : v));
  return image;
}

TEST(Compare, IdenticalImagesAreExactlyEqual) {
  const Image a = row({{10, 20, 30, 255}, {0, 0, 0, 0}});
  auto r = compare_images(a, a);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->max_error, 0.0);
  EXPECT_EQ(r->mean_error, 0.0);
  EXPECT_EQ(r->rmse, 0.0);
  EXPECT_TRUE(std::isinf(r->psnr));
  EXPECT_EQ(r->fail_pixels, 0u);
  EXPECT_EQ(r->verdict, Verdict::pass);
  EXPECT_EQ(r->pixels, 2u);
}

TEST(Compare, MetricsAreExact) {
  // Differences: pixel 0 red 3 levels; pixel 1 alpha 5 levels.
  const Image a = row({{10, 20, 30, 255}, {0, 0, 0, 255}});
  const Image b = row({{13, 20, 30, 255}, {0, 0, 0, 250}});
  CompareOptions o;
  o.fail = 0.015;  // 3.825 levels: pixel 1 fails, pixel 0 does not
  o.warn = 0.01;   // 2.55 levels: both warn
  o.fail_percent = 50;
  auto r = compare_images(a, b, o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->channels, 4);
  EXPECT_DOUBLE_EQ(r->channel[0].max, 3.0 / 255.0);
  EXPECT_DOUBLE_EQ(r->channel[0].mean, 1.5 / 255.0);
  EXPECT_EQ(r->channel[1].max, 0.0);
  EXPECT_EQ(r->channel[2].mean, 0.0);
  EXPECT_DOUBLE_EQ(r->channel[3].max, 5.0 / 255.0);
  EXPECT_DOUBLE_EQ(r->channel[3].mean, 2.5 / 255.0);
  EXPECT_DOUBLE_EQ(r->max_error, 5.0 / 255.0);
  EXPECT_EQ(r->max_x, 1);
  EXPECT_EQ(r->max_y, 0);
  EXPECT_EQ(r->max_channel, 3);
  EXPECT_DOUBLE_EQ(r->mean_error, 8.0 / 255.0 / 8.0);
  EXPECT_DOUBLE_EQ(r->rmse, std::sqrt(34.0 / 8.0) / 255.0);
  EXPECT_DOUBLE_EQ(r->psnr, -20.0 * std::log10(std::sqrt(34.0 / 8.0) / 255.0));
  EXPECT_EQ(r->fail_pixels, 1u);
  EXPECT_EQ(r->warn_pixels, 2u);
  EXPECT_DOUBLE_EQ(r->fail_percent, 50.0);
  EXPECT_DOUBLE_EQ(r->warn_percent, 100.0);
  // 1 failing pixel is not more than 50 % of 2: no fail; 2 warning pixels are more than 0 %.
  EXPECT_EQ(r->verdict, Verdict::warn);
  ASSERT_EQ(r->error_map.size(), 2u);
  EXPECT_FLOAT_EQ(r->error_map[0], static_cast<float>(3.0 / 255.0));
  EXPECT_FLOAT_EQ(r->error_map[1], static_cast<float>(5.0 / 255.0));
}

TEST(Compare, VerdictFollowsIdiff) {
  const Image a = row({{10, 20, 30, 255}, {0, 0, 0, 255}});
  const Image b = row({{13, 20, 30, 255}, {0, 0, 0, 250}});
  CompareOptions o;
  o.fail = 0.015;
  o.warn = 0.01;
  o.fail_percent = 49.9;
  EXPECT_EQ(compare_images(a, b, o)->verdict, Verdict::fail);
  o.fail_percent = 50;
  o.warn_percent = 100;
  EXPECT_EQ(compare_images(a, b, o)->verdict, Verdict::pass);
  o.hard_warn = 4.0 / 255.0;
  EXPECT_EQ(compare_images(a, b, o)->verdict, Verdict::warn);
  o.hard_fail = 4.0 / 255.0;
  EXPECT_EQ(compare_images(a, b, o)->verdict, Verdict::fail);
  // The default tolerances are idiff's: any difference at all fails.
  EXPECT_EQ(compare_images(a, b)->verdict, Verdict::fail);
}

TEST(Compare, AlphaCanBeLeftOut) {
  const Image a = row({{10, 20, 30, 255}, {0, 0, 0, 255}});
  const Image b = row({{13, 20, 30, 255}, {0, 0, 0, 250}});
  CompareOptions o;
  o.compare_alpha = false;
  auto r = compare_images(a, b, o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->channels, 3);
  EXPECT_DOUBLE_EQ(r->max_error, 3.0 / 255.0);
  EXPECT_EQ(r->channel[3].max, 0.0);
  EXPECT_DOUBLE_EQ(r->mean_error, 3.0 / 255.0 / 6.0);
  EXPECT_DOUBLE_EQ(r->rmse, std::sqrt(9.0 / 6.0) / 255.0);
  EXPECT_EQ(r->fail_pixels, 1u);
}

TEST(Compare, ShiftToleranceForgivesAMovedEdge) {
  const Image a = grey_row({0, 0, 255, 255, 255});
  const Image b = grey_row({0, 0, 0, 255, 255});
  auto exact = compare_images(a, b);
  ASSERT_TRUE(exact.ok());
  EXPECT_EQ(exact->fail_pixels, 1u);
  EXPECT_DOUBLE_EQ(exact->max_error, 1.0);
  EXPECT_EQ(exact->max_x, 2);
  CompareOptions o;
  o.shift_tolerance = 1;
  auto shifted = compare_images(a, b, o);
  ASSERT_TRUE(shifted.ok());
  EXPECT_EQ(shifted->max_error, 0.0);
  EXPECT_EQ(shifted->verdict, Verdict::pass);
}

TEST(Compare, ShiftToleranceDoesNotForgiveAMissingFeature) {
  // A one-pixel line present in one image only: no neighbour matches it, in either order.
  const Image line = grey_row({0, 0, 200, 0, 0});
  const Image none = grey_row({0, 0, 0, 0, 0});
  CompareOptions o;
  o.shift_tolerance = 1;
  for (const auto& [a, b] : {std::pair{&line, &none}, std::pair{&none, &line}}) {
    auto r = compare_images(*a, *b, o);
    ASSERT_TRUE(r.ok());
    EXPECT_DOUBLE_EQ(r->max_error, 200.0 / 255.0);
    EXPECT_EQ(r->fail_pixels, 1u);
    EXPECT_EQ(r->max_x, 2);
    EXPECT_EQ(r->verdict, Verdict::fail);
  }
}

TEST(Compare, ShiftToleranceWorksInTwoDimensions) {
  // A 4x4 white square on black, moved one pixel diagonally.
  Image a{8, 8, std::vector<std::uint8_t>(8 * 8 * 4, 0)};
  Image b = a;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      a.pixel(x, y)[3] = b.pixel(x, y)[3] = 255;
      if (x >= 2 && x < 6 && y >= 2 && y < 6) std::fill_n(a.pixel(x, y), 3, 255);
      if (x >= 3 && x < 7 && y >= 3 && y < 7) std::fill_n(b.pixel(x, y), 3, 255);
    }
  EXPECT_EQ(compare_images(a, b)->fail_pixels, 14u);
  CompareOptions o;
  o.shift_tolerance = 1;
  EXPECT_EQ(compare_images(a, b, o)->fail_pixels, 0u);
}

TEST(Compare, RejectsMismatchedSizesAndBadOptions) {
  auto r = compare_images(grey_row({0, 0}), grey_row({0}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_request);
  EXPECT_NE(r.error().message.find("2x1 against 1x1"), std::string::npos);
  // Negative sizes whose product would wrap to the buffer's size (-1 x -4 = 4 pixels).
  Image odd{-1, -4, std::vector<std::uint8_t>(16, 0)};
  r = compare_images(odd, odd);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_request);
  EXPECT_NE(r.error().message.find("negative size: -1x-4"), std::string::npos);
  CompareOptions o;
  o.fail = -1;
  EXPECT_EQ(validate(o).error().path, "/fail");
  o = {};
  o.warn_percent = 101;
  EXPECT_EQ(validate(o).error().path, "/warn_percent");
  o = {};
  o.fail = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(validate(o).ok());
  o = {};
  o.shift_tolerance = kMaxShiftTolerance + 1;
  EXPECT_EQ(validate(o).error().path, "/shift_tolerance");
}

TEST(Compare, HeatmapColours) {
  const Image reference = grey_row({90, 0, 0});
  const Image candidate = grey_row({90, 255, 51});
  auto r = compare_images(candidate, reference);
  ASSERT_TRUE(r.ok());
  const Image heat = diff_heatmap(*r, reference);
  ASSERT_EQ(heat.width, 3);
  // Equal: the reference's grey at a third: 90 / 3 = 30.
  EXPECT_EQ(heat.pixel(0, 0)[0], 30);
  EXPECT_EQ(heat.pixel(0, 0)[1], 30);
  // The largest error is full scale: yellow.
  EXPECT_EQ(heat.pixel(1, 0)[0], 255);
  EXPECT_EQ(heat.pixel(1, 0)[1], 255);
  EXPECT_EQ(heat.pixel(1, 0)[2], 90);
  // 51 / 255 of full scale is 0.6 of the first of three segments: 80 + 0.6 * 140 = 164 red.
  EXPECT_EQ(heat.pixel(2, 0)[0], 164);
  EXPECT_EQ(heat.pixel(2, 0)[3], 255);
  // A fixed scale saturates.
  const Image fixed = diff_heatmap(*r, reference, 0.1);
  EXPECT_EQ(fixed.pixel(2, 0)[1], 255);
}

TEST(Compare, VerdictNames) {
  EXPECT_EQ(to_string(Verdict::pass), "pass");
  EXPECT_EQ(to_string(Verdict::warn), "warn");
  EXPECT_EQ(to_string(Verdict::fail), "fail");
}

}  // namespace
}  // namespace shadepipe
