// Golden tier: each request in examples/ that has a baseline in tests/golden/ renders like
// it. The baselines are the images the README shows. A missing baseline fails; run with
// SHADEPIPE_UPDATE_GOLDEN=1 to (re)write them after an intended change, then look at them.
#include <gtest/gtest.h>

#include <shadepipe/json/json_text.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/renderer.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <tuple>

#include "gl_fixture.hpp"
#include "protocol/request.hpp"

namespace shadepipe {
namespace {

// Tolerances, after OpenImageIO idiff's --fail / --failpercent / --hardfail:
// - kFail = 2 levels: a different llvmpipe or driver version may round a fragment's
//   colour differently (one level each way);
// - kFailPercent = 0.5 %: rasterisers may disagree on which pixels a silhouette edge covers;
//   those are the pixels past kFail, and they stay a thin outline;
// - kHardFail = 64 levels on no more than kFailPercent: a wrong light, normal or material
//   moves whole regions by far more than this.
constexpr int kFail = 2;
constexpr double kFailPercent = 0.5;
constexpr int kHardFail = 64;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Each example with the lighting read from uniforms and compiled in as constants
/// (InlineLighting): both paths must match the one baseline.
class Golden : public ::testing::TestWithParam<std::tuple<const char*, InlineLighting>> {};

TEST_P(Golden, MatchesBaseline) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, Backend::automatic);
  const std::string name = std::get<0>(GetParam());
  const InlineLighting inline_lighting = std::get<1>(GetParam());
  const std::string request_path =
      std::string(SHADEPIPE_SOURCE_DIR) + "/examples/" + name + ".json";
  const std::string golden_path =
      std::string(SHADEPIPE_SOURCE_DIR) + "/tests/golden/" + name + ".png";
  auto json = parse_json_text(read_text(request_path));
  ASSERT_TRUE(json) << request_path << ": " << json.error().message;
  auto request = server::parse_request(json.value());
  ASSERT_TRUE(request) << request_path << ": " << request.error().message << " at "
                       << request.error().path;
  RendererOptions options;
  options.inline_lighting = inline_lighting;
  Renderer renderer(*ctx, options);
  auto out = renderer.render(request->scene);
  ASSERT_TRUE(out) << out.error().message;
  if (inline_lighting == InlineLighting::never) {
    EXPECT_EQ(out->stats.inlined_draws, 0);
  }
  // Every example with built-in shading has values a constant holds exactly.
  if (inline_lighting == InlineLighting::always) {
    EXPECT_GT(out->stats.inlined_draws, 0);
  }

  const char* update = std::getenv("SHADEPIPE_UPDATE_GOLDEN");
  if (update != nullptr && std::string(update) == "1" && inline_lighting == InlineLighting::never) {
    auto png = encode_png(out->image, PngOptions{9, PngFilter::adaptive, true});
    ASSERT_TRUE(png);
    testing::write_file(golden_path, png.value());
    GTEST_SKIP() << "rewrote " << golden_path;
  }
  std::ifstream probe(golden_path);
  ASSERT_TRUE(probe.good()) << "missing baseline " << golden_path
                            << " (SHADEPIPE_UPDATE_GOLDEN=1 writes it)";
  const std::string bytes = read_text(golden_path);
  auto expected =
      decode_png(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  ASSERT_TRUE(expected) << expected.error().message;
  ASSERT_EQ(expected->width, out->image.width);
  ASSERT_EQ(expected->height, out->image.height);

  const auto soft = testing::difference(out->image, expected.value(), kFail);
  const auto hard = testing::difference(out->image, expected.value(), kHardFail);
  const double pixels = double(out->image.width) * out->image.height;
  const double percent = 100.0 * double(soft.over) / pixels;
  const bool ok = percent <= kFailPercent && hard.over == 0;
  EXPECT_TRUE(ok) << name << ": " << soft.over << " pixels (" << percent
                  << " %) differ by more than " << kFail << " levels, " << hard.over
                  << " by more than " << kHardFail << "; largest difference " << soft.max;
  if (!ok)
    testing::write_failure_images(
        name + (inline_lighting == InlineLighting::always ? ".inlined" : ""), out->image,
        expected.value());
}

INSTANTIATE_TEST_SUITE_P(
    Examples, Golden,
    ::testing::Combine(::testing::Values("default", "gouraud_coarse_sphere", "phong_coarse_sphere",
                                         "lecture_light_in_front", "lecture_demo_light",
                                         "light_space_world", "light_space_view",
                                         "light_space_object", "transparency", "wireframe"),
                       ::testing::Values(InlineLighting::never, InlineLighting::always)),
    [](const auto& p) {
      return std::string(std::get<0>(p.param)) +
             (std::get<1>(p.param) == InlineLighting::always ? "_inlined" : "");
    });

}  // namespace
}  // namespace shadepipe
