// Image comparison for golden tests and autograders: per-channel error statistics, RMSE and
// PSNR, counts of pixels over a fail and a warn threshold, and a pass / warn / fail verdict
// with OpenImageIO idiff's rules (fail, fail_percent, hard_fail, warn, warn_percent,
// hard_warn). Optionally shift-tolerant: a pixel may match any pixel within a small radius in
// the other image, so that an edge one pixel off is forgiven while a missing feature is not.
// Pure CPU; api/COMPARE.md gives every definition.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>

namespace shadepipe {

enum class Verdict { pass, warn, fail };

/// "pass", "warn", "fail".
std::string_view to_string(Verdict verdict);

/// Tolerances, as idiff has them. Differences are per channel, in [0, 1] (an 8-bit level is
/// 1/255). A pixel "fails" when any compared channel differs by more than `fail`, and
/// "warns" when any differs by more than `warn` (a failing pixel warns too).
struct CompareOptions {
  double fail = 1e-6;         ///< per-channel difference above which a pixel fails
  double fail_percent = 0.0;  ///< percent of pixels that may fail before the image does
  double hard_fail = std::numeric_limits<double>::infinity();  ///< any difference above fails
  double warn = 1e-6;         ///< per-channel difference above which a pixel warns
  double warn_percent = 0.0;  ///< percent of pixels that may warn before the image does
  double hard_warn = std::numeric_limits<double>::infinity();  ///< any difference above warns
  /// 0: pixel against pixel. r > 0: a pixel's error is the smallest error against the pixels
  /// of the other image within r pixels (a (2r+1)^2 window), taken in both directions and
  /// the larger kept; at most kMaxShiftTolerance.
  int shift_tolerance = 0;
  bool compare_alpha = true;  ///< false: RGB only
};

inline constexpr int kMaxShiftTolerance = 4;

/// Checks that thresholds are non-negative (not NaN) and percentages in [0, 100]; the
/// Error's path names the option ("/fail_percent").
Status validate(const CompareOptions& options);

struct ChannelError {
  double max = 0.0;   ///< largest absolute difference, in [0, 1]
  double mean = 0.0;  ///< mean absolute difference over all pixels, in [0, 1]
};

struct CompareResult {
  int width = 0, height = 0;
  int channels = 4;                           ///< 4, or 3 without alpha
  std::array<ChannelError, 4> channel;        ///< r, g, b, a (a is zero when not compared)
  double max_error = 0.0;                     ///< largest difference of any channel of any pixel
  int max_x = 0, max_y = 0, max_channel = 0;  ///< where max_error was first found
  double mean_error = 0.0;                    ///< mean over every compared channel value
  double rmse = 0.0;  ///< sqrt of the mean squared difference over the same values
  /// 20 log10(1 / rmse) in dB; +infinity for identical images.
  double psnr = std::numeric_limits<double>::infinity();
  std::uint64_t pixels = 0;
  std::uint64_t fail_pixels = 0, warn_pixels = 0;
  double fail_percent = 0.0, warn_percent = 0.0;  ///< of all pixels, 0..100
  Verdict verdict = Verdict::pass;
  /// Per pixel, the largest channel difference (after shift matching), top row first.
  std::vector<float> error_map;
};

/// Compares two images of one size. Fails with invalid_request when the sizes differ (the
/// message gives both) or the options are invalid.
Result<CompareResult> compare_images(const Image& candidate, const Image& reference,
                                     const CompareOptions& options = {});

/// Compares two float images of one size (EXR, 16-bit TIFF, a float render) in their own
/// units, unclamped: a difference of 0.5 between 3.0 and 3.5 counts as 0.5, and the
/// thresholds apply to it as they are. A NaN in either image is an infinite difference
/// (the pixel fails whatever the threshold), unless both hold NaN there. Fails as above.
Result<CompareResult> compare_images(const FloatImage& candidate, const FloatImage& reference,
                                     const CompareOptions& options = {});

/// The verdict idiff gives for these counts: fail when more than fail_percent of the pixels
/// fail or max_error exceeds hard_fail; else warn when more than warn_percent warn or
/// max_error exceeds hard_warn; else pass.
Verdict verdict_for(const CompareResult& result, const CompareOptions& options);

/// A diff heatmap of the error map: where the images agree, the reference at a third of its
/// brightness in grey (so the picture stays readable); elsewhere a ramp from dark purple
/// through red to yellow, linear in the error, full at `full_scale` (0: the result's
/// max_error). Opaque, same size as the images.
Image diff_heatmap(const CompareResult& result, const Image& reference, double full_scale = 0.0);

}  // namespace shadepipe
