// Image comparison (compare.hpp). Eight-bit differences are taken in levels, exactly, and
// turned into [0, 1] units only when the statistics are summed up, so that a one-level
// difference is exactly 1/255 everywhere; float images are compared in their own units with
// the same code (a template over the two kinds). The threshold tests use idiff's
// `!(f <= threshold)` form.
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

/// How one kind of image is compared. Eight-bit images are compared in whole levels with
/// integer sums, turned into [0, 1] units only at the end (so one level is exactly 1/255);
/// float images in their own units, in double.
struct Levels {
  using Sample = std::uint8_t;
  using Diff = int;
  using Sum = std::uint64_t;
  static constexpr double kScale = 255.0;
  static Diff diff(Sample a, Sample b) { return std::abs(int(a) - int(b)); }
  static const Sample* pixel(const Image& i, int x, int y) { return i.pixel(x, y); }
  static const std::vector<Sample>& data(const Image& i) { return i.rgba; }
};
struct Floats {
  using Sample = double;
  using Diff = double;
  using Sum = double;
  static constexpr double kScale = 1.0;
  /// NaN against a number is the largest difference there is; NaN against NaN none.
  static Diff diff(Sample a, Sample b) {
    if (a == b || (std::isnan(a) && std::isnan(b))) return 0.0;
    const double d = std::abs(a - b);
    return std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
  }
  static const Sample* pixel(const FloatImage& i, int x, int y) { return i.pixel(x, y); }
  static const std::vector<Sample>& data(const FloatImage& i) { return i.rgba; }
};

/// Largest channel difference between two pixels.
template <class K>
typename K::Diff pixel_distance(const typename K::Sample* a, const typename K::Sample* b,
                                int channels) {
  typename K::Diff d = 0;
  for (int c = 0; c < channels; ++c) d = std::max(d, K::diff(a[c], b[c]));
  return d;
}

/// The pixel of `other` within `radius` of (x, y) closest to `self`'s pixel there.
template <class K, class I>
const typename K::Sample* best_match(const I& self, const I& other, int x, int y, int radius,
                                     int channels, typename K::Diff& distance) {
  const typename K::Sample* p = K::pixel(self, x, y);
  const typename K::Sample* best = K::pixel(other, x, y);
  distance = pixel_distance<K>(p, best, channels);
  for (int dy = -radius; dy <= radius && distance > 0; ++dy) {
    const int yy = y + dy;
    if (yy < 0 || yy >= other.height) continue;
    for (int dx = -radius; dx <= radius && distance > 0; ++dx) {
      const int xx = x + dx;
      if (xx < 0 || xx >= other.width) continue;
      const typename K::Sample* q = K::pixel(other, xx, yy);
      const typename K::Diff d = pixel_distance<K>(p, q, channels);
      if (d < distance) {
        distance = d;
        best = q;
      }
    }
  }
  return best;
}

template <class K, class I>
Result<CompareResult> compare(const I& candidate, const I& reference,
                              const CompareOptions& options) {
  using Diff = typename K::Diff;
  using Sum = typename K::Sum;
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
  if (K::data(candidate).size() != n * 4 || K::data(reference).size() != n * 4)
    return make_error(ErrorCode::invalid_request, "an image's pixel data does not match its size");

  CompareResult r;
  r.width = candidate.width;
  r.height = candidate.height;
  r.channels = options.compare_alpha ? 4 : 3;
  r.pixels = n;
  r.error_map.assign(n, 0.0f);
  const int channels = r.channels;
  const int radius = options.shift_tolerance;

  std::array<Sum, 4> sum{}, max{};
  Sum sum_sq = 0;
  Diff max_levels = -1;
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      const typename K::Sample* a = K::pixel(candidate, x, y);
      const typename K::Sample* b = K::pixel(reference, x, y);
      if (radius > 0) {
        // Both directions: a candidate edge must lie near a reference edge and vice versa,
        // so that a feature missing from either image is never forgiven.
        Diff d_ab = 0, d_ba = 0;
        const typename K::Sample* match_b =
            best_match<K>(candidate, reference, x, y, radius, channels, d_ab);
        const typename K::Sample* match_a =
            best_match<K>(reference, candidate, x, y, radius, channels, d_ba);
        if (d_ba > d_ab) {
          a = match_a;
        } else {
          b = match_b;
        }
      }
      Diff pixel_max = 0;
      for (int c = 0; c < channels; ++c) {
        const Diff d = K::diff(a[c], b[c]);
        sum[c] += Sum(d);
        sum_sq += Sum(d) * Sum(d);
        max[c] = std::max<Sum>(max[c], Sum(d));
        if (d > max_levels) {
          max_levels = d;
          r.max_x = x;
          r.max_y = y;
          r.max_channel = c;
        }
        pixel_max = std::max(pixel_max, d);
      }
      const double f = pixel_max / K::kScale;
      r.error_map[std::size_t(y) * r.width + x] = static_cast<float>(f);
      if (!(f <= options.fail)) ++r.fail_pixels;
      if (!(f <= options.warn)) ++r.warn_pixels;
    }
  }
  const double values = static_cast<double>(n) * channels;
  Sum total = 0;
  for (int c = 0; c < channels; ++c) {
    r.channel[c].max = static_cast<double>(max[c]) / K::kScale;
    r.channel[c].mean =
        n > 0 ? static_cast<double>(sum[c]) / K::kScale / static_cast<double>(n) : 0.0;
    total += sum[c];
  }
  r.max_error = std::max<Diff>(max_levels, 0) / K::kScale;
  if (n > 0) {
    r.mean_error = static_cast<double>(total) / K::kScale / values;
    r.rmse = std::sqrt(static_cast<double>(sum_sq) / values) / K::kScale;
    r.fail_percent = 100.0 * static_cast<double>(r.fail_pixels) / static_cast<double>(n);
    r.warn_percent = 100.0 * static_cast<double>(r.warn_pixels) / static_cast<double>(n);
  }
  r.psnr = r.rmse > 0.0 ? -20.0 * std::log10(r.rmse) : std::numeric_limits<double>::infinity();
  r.verdict = verdict_for(r, options);
  return r;
}

}  // namespace

Result<CompareResult> compare_images(const Image& candidate, const Image& reference,
                                     const CompareOptions& options) {
  return compare<Levels>(candidate, reference, options);
}

Result<CompareResult> compare_images(const FloatImage& candidate, const FloatImage& reference,
                                     const CompareOptions& options) {
  return compare<Floats>(candidate, reference, options);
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
