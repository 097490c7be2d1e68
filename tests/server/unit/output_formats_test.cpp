// "output": {"format": "exr" | "tiff", "precision", "depth"} and "op": "compare" against a
// stored reference image, without GL: the float64 reference renderer's EXR is its truth
// unquantised, the reply names the format, and hostile reference files fail with typed
// errors at their field. The OpenImageIO cases skip with a message in a build without it,
// where the formats must answer unsupported_format at /output/format instead.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include <shadepipe/image_codec.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/reference.hpp>

#include "protocol/compare_report.hpp"
#include "protocol/reply.hpp"
#include "request_parsing.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {
namespace {

using nlohmann::json;
using testing::Bytes;
using testing::parse_fail;
using testing::parse_ok;

#define OIIO_OR_SKIP()                                                            \
  if (!image_codec_built())                                                       \
    GTEST_SKIP() << "this build has no OpenImageIO module (SHADEPIPE_WITH_OIIO)"; \
  static_assert(true)

/// A small scene lit by a light four times as bright as 1: its highlight is far above 1.
json bright_scene() {
  return {{"backend", "reference"},
          {"width", 24},
          {"height", 16},
          {"msaa", 1},
          {"lights", {{{"position", {2, 3, 4, 1}}, {"diffuse", {4, 4, 4}}}}}};
}

std::unique_ptr<RenderService> cpu_service() {
  auto s = RenderService::create(ContextOptions{}, false);
  EXPECT_TRUE(s) << s.error().message;
  return s ? std::move(s.value()) : nullptr;
}

TEST(OutputFormats, ParsesFormatPrecisionAndDepth) {
  const Request png = parse_ok(json::object());
  EXPECT_EQ(png.output.format, ImageFormat::png);
  const Error depth_png = parse_fail({{"output", {{"depth", true}}}});
  EXPECT_EQ(depth_png.code, ErrorCode::invalid_request);
  EXPECT_EQ(depth_png.path, "/output/depth");
  const Error jpeg = parse_fail({{"output", {{"format", "jpeg"}}}});
  EXPECT_EQ(jpeg.path, "/output/format");
  if (!image_codec_built()) {
    const Error e = parse_fail({{"output", {{"format", "exr"}}}});
    EXPECT_EQ(e.code, ErrorCode::unsupported_format);
    EXPECT_EQ(e.path, "/output/format");
    EXPECT_NE(e.message.find("\"exr\""), std::string::npos) << e.message;
    return;
  }
  const Request exr =
      parse_ok({{"output", {{"format", "exr"}, {"precision", "float"}, {"depth", true}}}});
  EXPECT_EQ(exr.output.format, ImageFormat::exr);
  EXPECT_TRUE(exr.output.exr_float);
  EXPECT_TRUE(exr.output.depth);
  EXPECT_EQ(parse_fail({{"output", {{"format", "tiff"}, {"precision", "half"}}}}).path,
            "/output/precision");
  EXPECT_EQ(parse_fail({{"output", {{"format", "exr"}, {"compression", 3}}}}).path,
            "/output/compression");
  EXPECT_EQ(parse_fail({{"output", {{"format", "tiff"}, {"depth", true}}}}).path, "/output/depth");
}

TEST(OutputFormats, ReferenceBackendWritesItsUnclampedTruthToFloatExr) {
  OIIO_OR_SKIP();
  json j = bright_scene();
  j["output"] = {{"format", "exr"}, {"precision", "float"}};
  const Request request = parse_ok(j);
  auto service = cpu_service();
  ASSERT_TRUE(service);
  auto result = service->render(request);
  ASSERT_TRUE(result) << result.error().message;
  EXPECT_EQ(result->format, ImageFormat::exr);
  const ReplyBody body = render_reply_body(result.value());
  EXPECT_EQ(body.fields.at("format"), "exr");
  EXPECT_EQ(body.images.at(0).type, "image/x-exr");

  ReferenceOptions unclamped;
  unclamped.clamp = false;
  auto truth = render_reference(request.scene, unclamped);
  ASSERT_TRUE(truth);
  auto codec = ImageCodec::load(ImageFormat::exr);
  ASSERT_TRUE(codec);
  auto decoded = codec.value()->decode(result->png);
  ASSERT_TRUE(decoded) << decoded.error().message;
  ASSERT_EQ(decoded->rgba.size(), truth->rgba.size());
  double brightest = 0.0;
  for (std::size_t i = 0; i < truth->rgba.size(); ++i) {
    ASSERT_EQ(decoded->rgba[i], static_cast<float>(truth->rgba[i])) << "value " << i;
    brightest = std::max(brightest, truth->rgba[i]);
  }
  EXPECT_GT(brightest, 1.5) << "the bright light's highlight survives unclamped";
}

TEST(OutputFormats, TiffIsSixteenBitsAndTheReplySaysSo) {
  OIIO_OR_SKIP();
  json j = bright_scene();
  j["output"] = {{"format", "tiff"}, {"encoding", "base64"}};
  auto service = cpu_service();
  ASSERT_TRUE(service);
  auto result = service->render(parse_ok(j));
  ASSERT_TRUE(result) << result.error().message;
  ASSERT_EQ(sniff_image_format(result->png), ImageFormat::tiff);
  auto codec = ImageCodec::load(ImageFormat::tiff);
  ASSERT_TRUE(codec);
  auto decoded = codec.value()->decode(result->png);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->bits, 16);
  const ReplyMessage m =
      success_message(1, json{{"fields", render_reply_body(*result).fields}},
                      render_reply_body(*result).images, OutputOptions::Encoding::base64, {});
  EXPECT_EQ(m.header.at("image").at("type"), "image/tiff");
}

TEST(OutputFormats, DepthNeedsTheGlBackend) {
  OIIO_OR_SKIP();
  json j = bright_scene();
  j["output"] = {{"format", "exr"}, {"depth", true}};
  auto service = cpu_service();
  ASSERT_TRUE(service);
  auto result = service->render(parse_ok(j));
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(result.error().path, "/output/depth");
}

/// A compare request of bright_scene() (with `changes` merged in) against `reference` as
/// blob 0.
Result<CompareOutcome> compare_with(const json& output, const Bytes& reference,
                                    const json& changes = json::object()) {
  json j = bright_scene();
  j.merge_patch(changes);
  j["op"] = "compare";
  j["output"] = output;
  j["reference"] = {{"image", {{"blob", 0}}}};
  j["tolerance"] = {{"fail", 1e-6}};
  auto request = testing::parse(j, {reference});
  if (!request) return request.error();
  auto service = cpu_service();
  return service->compare(request.value());
}

TEST(CompareWithFile, PngReferenceComparesInLevels) {
  auto service = cpu_service();
  ASSERT_TRUE(service);
  auto rendered = service->render(parse_ok(bright_scene()));
  ASSERT_TRUE(rendered);
  auto same = compare_with(json::object(), rendered->png);
  ASSERT_TRUE(same) << same.error().message;
  EXPECT_EQ(same->metrics.verdict, Verdict::pass);
  EXPECT_EQ(same->reference_file, ImageFormat::png);

  auto garbage = compare_with(json::object(), Bytes{'G', 'I', 'F', '8', '9', 'a'});
  ASSERT_FALSE(garbage);
  EXPECT_EQ(garbage.error().code, ErrorCode::image_decode);
  EXPECT_EQ(garbage.error().path, "/reference/image/blob");
  const Error both = parse_fail(
      {{"op", "compare"}, {"reference", {{"image", {{"blob", 0}}}, {"shading", "flat"}}}},
      {rendered->png});
  EXPECT_EQ(both.code, ErrorCode::invalid_request);
}

TEST(CompareWithFile, ExrReferenceComparesInFloatAboveOne) {
  OIIO_OR_SKIP();
  json j = bright_scene();
  j["output"] = {{"format", "exr"}, {"precision", "float"}};
  auto service = cpu_service();
  ASSERT_TRUE(service);
  auto truth = service->render(parse_ok(j));
  ASSERT_TRUE(truth) << truth.error().message;

  auto same = compare_with(j["output"], truth->png);
  ASSERT_TRUE(same) << same.error().message;
  EXPECT_EQ(same->metrics.verdict, Verdict::pass);
  EXPECT_LT(same->metrics.max_error, 1e-6);  // float64 against its float rounding
  EXPECT_EQ(same->reference_file, ImageFormat::exr);

  // A brighter candidate: in float the highlight differs by more than 1, in the units of
  // the images; with PNG output the same pair is compared in 8-bit levels, clamped at 1.
  const json brighter = {{"exposure", 1.5}};
  auto in_float = compare_with(json{{"format", "exr"}}, truth->png, brighter);
  ASSERT_TRUE(in_float) << in_float.error().message;
  EXPECT_EQ(in_float->metrics.verdict, Verdict::fail);
  EXPECT_GT(in_float->metrics.max_error, 1.0);
  auto in_levels = compare_with(json::object(), truth->png, brighter);
  ASSERT_TRUE(in_levels) << in_levels.error().message;
  EXPECT_LE(in_levels->metrics.max_error, 1.0);
  EXPECT_GT(in_levels->metrics.max_error, 0.0);

  // A reference of another size, and a truncated one.
  json small = j;
  small["width"] = 12;
  auto other = service->render(parse_ok(small));
  ASSERT_TRUE(other);
  auto sized = compare_with(j["output"], other->png);
  ASSERT_FALSE(sized);
  EXPECT_EQ(sized.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(sized.error().path, "/reference/image/blob");
  EXPECT_NE(sized.error().message.find("differ in size"), std::string::npos)
      << sized.error().message;
  auto cut = compare_with(j["output"], Bytes(truth->png.begin(), truth->png.end() - 40));
  ASSERT_FALSE(cut);
  EXPECT_EQ(cut.error().code, ErrorCode::image_decode) << cut.error().message;
}

}  // namespace
}  // namespace shadepipe::server
