// Image comparison (compare.hpp). Differences are taken in 8-bit levels, exactly, and turned
// into [0, 1] units only when the statistics are summed up, so that a one-level difference is
// exactly 1/255 everywhere. The threshold tests use idiff's `!(f <= threshold)` form.
#include <shadepipe/compare.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

namespace shadepipe {

std::string_view to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::pass:
      return "pass";
    case Verdict::warn:
      return "warn";
    case Verdict::fail:
      return "fail";
  }
  return "fail";
}

Status validate(const CompareOptions& o) {
  const std::pair<const char*, double> thresholds[] = {{"/fail", o.fail},
                                                       {"/hard_fail", o.hard_fail},
                                                       {"/warn", o.warn},
                                                       {"/hard_warn", o.hard_warn}};
  for (const auto& [path, v] : thresholds)
    if (!(v >= 0.0))
      return make_error(ErrorCode::invalid_request,
                        std::string(path + 1) + " must be a non-negative difference", path);
  const std::pair<const char*, double> percents[] = {{"/fail_percent", o.fail_percent},
                                                     {"/warn_percent", o.warn_percent}};
  for (const auto& [path, v] : percents)
    if (!(v >= 0.0 && v <= 100.0))
      return make_error(ErrorCode::invalid_request,
                        std::string(path + 1) + " must be a percentage in [0, 100]", path);
  if (o.shift_tolerance < 0 || o.shift_tolerance > kMaxShiftTolerance)
    return make_error(
        ErrorCode::invalid_request,
        "shift_tolerance must be between 0 and " + std::to_string(kMaxShiftTolerance) + " pixels",
        "/shift_tolerance");
  return Ok{};
}

Verdict verdict_for(const CompareResult& r, const CompareOptions& o) {
  const double n = static_cast<double>(r.pixels);
  if (static_cast<double>(r.fail_pixels) > o.fail_percent / 100.0 * n || r.max_error > o.hard_fail)
    return Verdict::fail;
  if (static_cast<double>(r.warn_pixels) > o.warn_percent / 100.0 * n || r.max_error > o.hard_warn)
    return Verdict::warn;
  return Verdict::pass;
}

namespace {

/// Largest channel difference between two pixels, in levels.
int pixel_distance(const std::uint8_t* a, const std::uint8_t* b, int channels) {
  int d = 0;
  for (int c = 0; c < channels; ++c) d = std::max(d, std::abs(int(a[c]) - int(b[c])));
  return d;
}

/// The pixel of `other` within `radius` of (x, y) closest to `self`'s pixel there.
const std::uint8_t* best_match(const Image& self, const Image& other, int x, int y, int radius,
                               int channels, int& distance) {
  const std::uint8_t* p = self.pixel(x, y);
  const std::uint8_t* best = other.pixel(x, y);
  distance = pixel_distance(p, best, channels);
  for (int dy = -radius; dy <= radius && distance > 0; ++dy) {
    const int yy = y + dy;
    if (yy < 0 || yy >= other.height) continue;
    for (int dx = -radius; dx <= radius && distance > 0; ++dx) {
      const int xx = x + dx;
      if (xx < 0 || xx >= other.width) continue;
      const std::uint8_t* q = other.pixel(xx, yy);
      const int d = pixel_distance(p, q, channels);
      if (d < distance) {
        distance = d;
        best = q;
      }
    }
  }
  return best;
}

}  // namespace

Result<CompareResult> compare_images(const Image& candidate, const Image& reference,
                                     const CompareOptions& options) {
  if (auto s = validate(options); !s) return s.error();
  if (candidate.width != reference.width || candidate.height != reference.height)
    return make_error(ErrorCode::invalid_request,
                      "the images differ in size: " + std::to_string(candidate.width) + "x" +
                          std::to_string(candidate.height) + " against " +
                          std::to_string(reference.width) + "x" + std::to_string(reference.height));
  if (candidate.width < 0 || candidate.height < 0)
    return make_error(ErrorCode::invalid_request,
                      "an image has a negative size: " + std::to_string(candidate.width) + "x" +
                          std::to_string(candidate.height));
  const std::size_t n = std::size_t(candidate.width) * std::size_t(candidate.height);
  if (candidate.rgba.size() != n * 4 || reference.rgba.size() != n * 4)
    return make_error(ErrorCode::invalid_request, "an image's pixel data does not match its size");

  CompareResult r;
  r.width = candidate.width;
  r.height = candidate.height;
  r.channels = options.compare_alpha ? 4 : 3;
  r.pixels = n;
  r.error_map.assign(n, 0.0f);
  const int channels = r.channels;
  const int radius = options.shift_tolerance;

  std::array<std::uint64_t, 4> sum{}, max{};
  std::uint64_t sum_sq = 0;
  int max_levels = -1;
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      const std::uint8_t* a = candidate.pixel(x, y);
      const std::uint8_t* b = reference.pixel(x, y);
      if (radius > 0) {
        // Both directions: a candidate edge must lie near a reference edge and vice versa,
        // so that a feature missing from either image is never forgiven.
        int d_ab = 0, d_ba = 0;
        const std::uint8_t* match_b =
            best_match(candidate, reference, x, y, radius, channels, d_ab);
        const std::uint8_t* match_a =
            best_match(reference, candidate, x, y, radius, channels, d_ba);
        if (d_ba > d_ab) {
          a = match_a;
        } else {
          b = match_b;
        }
      }
      int pixel_max = 0;
      for (int c = 0; c < channels; ++c) {
        const int d = std::abs(int(a[c]) - int(b[c]));
        sum[c] += std::uint64_t(d);
        sum_sq += std::uint64_t(d) * std::uint64_t(d);
        max[c] = std::max<std::uint64_t>(max[c], std::uint64_t(d));
        if (d > max_levels) {
          max_levels = d;
          r.max_x = x;
          r.max_y = y;
          r.max_channel = c;
        }
        pixel_max = std::max(pixel_max, d);
      }
      const double f = pixel_max / 255.0;
      r.error_map[std::size_t(y) * r.width + x] = static_cast<float>(f);
      if (!(f <= options.fail)) ++r.fail_pixels;
      if (!(f <= options.warn)) ++r.warn_pixels;
    }
  }
  const double values = static_cast<double>(n) * channels;
  std::uint64_t total = 0;
  for (int c = 0; c < channels; ++c) {
    r.channel[c].max = static_cast<double>(max[c]) / 255.0;
    r.channel[c].mean = n > 0 ? static_cast<double>(sum[c]) / 255.0 / static_cast<double>(n) : 0.0;
    total += sum[c];
  }
  r.max_error = std::max(max_levels, 0) / 255.0;
  if (n > 0) {
    r.mean_error = static_cast<double>(total) / 255.0 / values;
    r.rmse = std::sqrt(static_cast<double>(sum_sq) / values) / 255.0;
    r.fail_percent = 100.0 * static_cast<double>(r.fail_pixels) / static_cast<double>(n);
    r.warn_percent = 100.0 * static_cast<double>(r.warn_pixels) / static_cast<double>(n);
  }
  r.psnr = r.rmse > 0.0 ? -20.0 * std::log10(r.rmse) : std::numeric_limits<double>::infinity();
  r.verdict = verdict_for(r, options);
  return r;
}

Image diff_heatmap(const CompareResult& result, const Image& reference, double full_scale) {
  Image out{result.width, result.height,
            std::vector<std::uint8_t>(std::size_t(result.width) * result.height * 4, 255)};
  const double scale = full_scale > 0.0 ? full_scale : std::max(result.max_error, 1.0 / 255.0);
  // Ramp stops: a small error is already visibly purple, the largest yellow.
  constexpr double kStops[][3] = {{80, 0, 110}, {220, 30, 40}, {255, 140, 0}, {255, 255, 90}};
  constexpr int kSegments = 3;
  const bool with_reference = reference.width == result.width &&
                              reference.height == result.height &&
                              reference.rgba.size() == out.rgba.size();
  for (std::size_t i = 0; i < result.error_map.size(); ++i) {
    std::uint8_t* o = &out.rgba[i * 4];
    const double e = result.error_map[i];
    if (e <= 0.0) {
      double grey = 0.0;
      if (with_reference) {
        const std::uint8_t* p = &reference.rgba[i * 4];
        grey = (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) / 3.0;
      }
      o[0] = o[1] = o[2] = static_cast<std::uint8_t>(std::lround(grey));
      continue;
    }
    const double t = std::min(e / scale, 1.0) * kSegments;
    const int k = std::min(static_cast<int>(t), kSegments - 1);
    const double f = t - k;
    for (int c = 0; c < 3; ++c)
      o[c] = static_cast<std::uint8_t>(
          std::lround(kStops[k][c] + (kStops[k + 1][c] - kStops[k][c]) * f));
  }
  return out;
}

}  // namespace shadepipe
