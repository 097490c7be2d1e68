// libFuzzer target: the compare metrics (render/src/image/compare.cpp) on two images and tolerances
// from the input.
//
// Input, read with FuzzedDataProvider: width and height (1..32; one input in 8 gives the
// two images different sizes), the options (thresholds as arbitrary doubles, NaN and
// negatives included, percentages, shift_tolerance -1..5, compare_alpha) and the pixels of
// both images (the remaining bytes, the reference a shifted copy of the candidate's bytes
// with some of them changed, so that near-equal images are common).
//
// Invalid options or sizes must give invalid_request; otherwise every metric is finite and
// in range (differences in [0, 1], means below maxima, rmse between mean and max, percents
// in [0, 100], PSNR finite and non-negative or +inf exactly when rmse is 0), the counts add
// up, the verdict is verdict_for's, max_error is at (max_x, max_y), the error map matches,
// an image against itself is a pass with no error, and shift tolerance never makes the
// largest error larger. The heatmap is opaque and the images' size.
#include <fuzzer/FuzzedDataProvider.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <shadepipe/compare.hpp>
#include <shadepipe/image.hpp>

#include "fuzz_support.hpp"

namespace {

using shadepipe::fuzz::check;
using namespace shadepipe;

bool in_unit(double v) {
  return v >= 0.0 && v <= 1.0;
}

void check_metrics(const CompareResult& r, const Image& a, const CompareOptions& o) {
  const std::uint64_t n = std::uint64_t(a.width) * std::uint64_t(a.height);
  check(r.width == a.width && r.height == a.height && r.pixels == n, "sizes");
  check(r.channels == (o.compare_alpha ? 4 : 3), "channels");
  constexpr double kSlack = 1e-12;
  check(in_unit(r.max_error) && in_unit(r.mean_error) && in_unit(r.rmse), "errors in [0, 1]");
  check(r.mean_error <= r.max_error + kSlack, "mean <= max");
  check(r.rmse + kSlack >= r.mean_error && r.rmse <= r.max_error + kSlack, "mean <= rmse <= max");
  for (int c = 0; c < 4; ++c) {
    const ChannelError& e = r.channel[c];
    check(in_unit(e.max) && in_unit(e.mean) && e.mean <= e.max + kSlack, "channel in range");
    check(e.max <= r.max_error, "a channel's max <= max_error");
    if (c >= r.channels) check(e.max == 0.0 && e.mean == 0.0, "an uncompared channel is zero");
  }
  if (r.rmse > 0.0) {
    check(std::isfinite(r.psnr) && r.psnr >= 0.0, "finite non-negative psnr");
  } else {
    check(std::isinf(r.psnr) && r.psnr > 0.0 && r.max_error == 0.0, "+inf psnr when equal");
  }
  check(r.fail_pixels <= n && r.warn_pixels <= n, "counts <= pixels");
  check(r.fail_percent >= 0.0 && r.fail_percent <= 100.0, "fail_percent in [0, 100]");
  check(r.warn_percent >= 0.0 && r.warn_percent <= 100.0, "warn_percent in [0, 100]");
  check(r.verdict == verdict_for(r, o), "the verdict is verdict_for's");
  check(r.error_map.size() == n, "one error per pixel");
  float map_max = 0.0f;
  std::uint64_t fails = 0, warns = 0;
  for (const float e : r.error_map) {
    check(e >= 0.0f && e <= 1.0f, "error map in [0, 1]");
    map_max = std::max(map_max, e);
    const double f = std::round(double(e) * 255.0) / 255.0;  // the map is float, levels exact
    fails += !(f <= o.fail);
    warns += !(f <= o.warn);
  }
  check(fails == r.fail_pixels && warns == r.warn_pixels, "counts match the error map");
  check(std::abs(double(map_max) - r.max_error) < 1e-6, "the map's largest error is max_error");
  check(r.max_x >= 0 && r.max_x < a.width && r.max_y >= 0 && r.max_y < a.height &&
            r.max_channel >= 0 && r.max_channel < r.channels,
        "max_error's location is in the image");
  check(
      std::abs(double(r.error_map[std::size_t(r.max_y) * a.width + r.max_x]) - r.max_error) < 1e-6,
      "max_error is found at (max_x, max_y)");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider p(data, size);
  const int width = p.ConsumeIntegralInRange(1, 32);
  const int height = p.ConsumeIntegralInRange(1, 32);
  const bool other_size = p.ConsumeIntegralInRange(0, 7) == 0;
  CompareOptions o;
  const auto threshold = [&p](double usual) {
    switch (p.ConsumeIntegralInRange(0, 3)) {
      case 0:
        return usual;
      case 1:
        return p.ConsumeIntegralInRange(0, 255) / 255.0;
      case 2:
        return p.ConsumeProbability<double>();
      default:
        return p.ConsumeFloatingPoint<double>();  // NaN, infinities, negatives
    }
  };
  o.fail = threshold(1e-6);
  o.warn = threshold(1e-6);
  o.hard_fail = threshold(o.hard_fail);
  o.hard_warn = threshold(o.hard_warn);
  o.fail_percent = p.ConsumeBool() ? p.ConsumeFloatingPointInRange(0.0, 100.0) : threshold(0.0);
  o.warn_percent = p.ConsumeBool() ? p.ConsumeFloatingPointInRange(0.0, 100.0) : threshold(0.0);
  o.shift_tolerance = p.ConsumeIntegralInRange(-1, kMaxShiftTolerance + 1);
  o.compare_alpha = p.ConsumeBool();
  const std::size_t shift = p.ConsumeIntegralInRange<std::size_t>(0, 8);
  const std::uint8_t change_every = p.ConsumeIntegral<std::uint8_t>();
  const double full_scale = p.ConsumeBool() ? 0.0 : p.ConsumeProbability<double>();
  const std::vector<std::uint8_t> bytes = p.ConsumeRemainingBytes<std::uint8_t>();

  const std::size_t n = std::size_t(width) * std::size_t(height) * 4;
  Image a{width, height, std::vector<std::uint8_t>(n)};
  Image b{width, height, std::vector<std::uint8_t>(n)};
  for (std::size_t i = 0; i < n; ++i) {
    a.rgba[i] = bytes.empty() ? 0 : bytes[i % bytes.size()];
    b.rgba[i] = bytes.empty() ? 0 : bytes[(i + shift) % bytes.size()];
    if (change_every != 0 && i % change_every == 0) b.rgba[i] = static_cast<std::uint8_t>(~i);
  }
  if (other_size) b = Image{width + 1, height, std::vector<std::uint8_t>(n + 4 * height)};

  auto r = compare_images(a, b, o);
  if (!validate(o).ok() || other_size) {
    check(!r.ok() && r.error().code == ErrorCode::invalid_request,
          "bad options or sizes give invalid_request");
    return 0;
  }
  check(r.ok(), "valid options and equal sizes compare");
  check_metrics(r.value(), a, o);

  auto self = compare_images(a, a, o);
  check(self.ok(), "an image compares with itself");
  check_metrics(self.value(), a, o);
  check(self->max_error == 0.0 && self->fail_pixels == 0 && self->warn_pixels == 0 &&
            self->verdict == Verdict::pass,
        "an image against itself passes with no error");

  if (o.shift_tolerance > 0) {
    CompareOptions exact = o;
    exact.shift_tolerance = 0;
    auto e = compare_images(a, b, exact);
    check(e.ok() && r->max_error <= e->max_error, "shift tolerance never adds error");
  }

  const Image heat = diff_heatmap(r.value(), b, full_scale);
  check(heat.width == width && heat.height == height && heat.rgba.size() == n, "heatmap size");
  check(heat.opaque(), "the heatmap is opaque");
  return 0;
}
