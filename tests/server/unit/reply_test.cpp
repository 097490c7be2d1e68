// Replies and the translation of errors into them (server/protocol/reply.hpp): codes, one-line
// headers, base64, and the blob lengths a header declares.
#include <gtest/gtest.h>

#include <string>

#include "protocol/render_result.hpp"
#include "protocol/reply.hpp"

namespace shadepipe::server {
namespace {

using nlohmann::json;

TEST(Reply, ErrorReplyIsOneLineWithCodeMessageAndPath) {
  const Reply r = error_reply(
      json("a"), reply_error(make_error(ErrorCode::invalid_request, "bad\nthing", "/width")));
  EXPECT_EQ(r.header,
            R"({"id":"a","ok":false,"error":{"code":"invalid_request","message":"bad\nthing",)"
            R"("path":"/width"}})"
            "\n");
  EXPECT_TRUE(r.blobs.empty());
}

TEST(Reply, PathIsOmittedWhenThereIsNone) {
  const Reply r = error_reply(nullptr, reply_error(ServiceError::overloaded, "busy"));
  EXPECT_EQ(r.header, R"({"id":null,"ok":false,"error":{"code":"overloaded","message":"busy"}})"
                      "\n");
}

TEST(Reply, HeaderErrorsGetProtocolCodes) {
  EXPECT_EQ(header_error(make_error(ErrorCode::invalid_request, "malformed JSON: x")).code,
            "invalid_json");
  EXPECT_EQ(header_error(make_error(ErrorCode::invalid_request, "request is not valid UTF-8")).code,
            "invalid_utf8");
  EXPECT_EQ(header_error(make_error(ErrorCode::invalid_request, "duplicate key", "/a")).code,
            "invalid_request");
  EXPECT_EQ(header_error(make_error(ErrorCode::limit_exceeded, "deep", "/x")).code,
            "limit_exceeded");
}

TEST(Reply, FramingFailuresGetProtocolCodes) {
  const FrameReader::Failure f{FrameErrorCode::header_too_large, "long", false};
  EXPECT_EQ(reply_error(f).code, "header_too_large");
}

TEST(Reply, InvalidUtf8InAMessageIsReplacedNotThrown) {
  const Reply r = error_reply(
      nullptr, reply_error(make_error(ErrorCode::shader_compile, std::string("log \xff end"))));
  EXPECT_NE(r.header.find("log \xEF\xBF\xBD end"), std::string::npos);
}

TEST(Reply, RenderReplyWithBlobOrBase64) {
  const ReplyJson result = {{"fields", {{"width", 2}, {"height", 1}, {"backend", "egl-device"}}},
                            {"stats", {{"parse_ms", 1.0}}}};
  const SupervisorTimings t{0.5, 2.0, 3.0};
  const Reply blob =
      success_reply(7, result, {{"image", "PNG!"}}, OutputOptions::Encoding::binary, t);
  const json h = json::parse(blob.header);
  EXPECT_EQ(h["blobs"], json::parse(R"([{"name":"image","type":"image/png","bytes":4}])"));
  EXPECT_EQ(blob.blobs, std::vector<std::string>{"PNG!"});
  EXPECT_DOUBLE_EQ(h["stats"]["parse_ms"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(h["stats"]["queue_ms"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(h["stats"]["total_ms"].get<double>(), 3.0);
  EXPECT_TRUE(blob.header.starts_with(R"({"id":7,"ok":true,"width":2,"height":1,)"));

  const Reply b64 =
      success_reply(7, result, {{"image", "PNG!"}}, OutputOptions::Encoding::base64, t);
  const json g = json::parse(b64.header);
  EXPECT_TRUE(b64.blobs.empty());
  EXPECT_EQ(g["blobs"], json::array());
  EXPECT_EQ(g["image"]["base64"], "UE5HIQ==");
}

TEST(Reply, SeveralImagesInOrder) {
  const ReplyJson result = {{"fields", {{"verdict", "pass"}}}};
  const Reply r = success_reply(nullptr, result, {{"image", "ab"}, {"heatmap", "cde"}},
                                OutputOptions::Encoding::binary, {});
  const json h = json::parse(r.header);
  EXPECT_EQ(h["blobs"][0]["name"], "image");
  EXPECT_EQ(h["blobs"][1]["name"], "heatmap");
  EXPECT_EQ(h["blobs"][1]["bytes"], 3);
  EXPECT_EQ(r.blobs, (std::vector<std::string>{"ab", "cde"}));
  const Reply b = success_reply(nullptr, result, {{"image", "ab"}, {"heatmap", "cde"}},
                                OutputOptions::Encoding::base64, {});
  const json g = json::parse(b.header);
  EXPECT_EQ(g["heatmap"]["base64"], "Y2Rl");
  EXPECT_EQ(g["image"]["base64"], "YWI=");
}

TEST(Reply, ErrorDetailIsKept) {
  ReplyError e{"shader_compile", "no", "/shaders/fragment", ReplyJson::object()};
  e.detail["stage"] = "fragment";
  e.detail["log"] = "0:3(1): error";
  const ReplyError back = reply_error_from_json(to_json(e));
  EXPECT_EQ(back.detail["stage"], "fragment");
  EXPECT_EQ(back.detail["log"], "0:3(1): error");
  EXPECT_EQ(to_json(back).dump(), to_json(e).dump());
}

TEST(Reply, Base64) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode(std::string("\xff\x00\xfe", 3)), "/wD+");
}

TEST(Reply, DeclaredBlobLengths) {
  EXPECT_EQ(declared_blob_lengths(json::parse(R"({"blobs":[3,0,5.0]})")),
            (std::vector<std::uint64_t>{3, 0, 5}));
  EXPECT_EQ(declared_blob_lengths(ReplyJson::parse(R"({"blobs":[{"name":"image","bytes":9}]})")),
            (std::vector<std::uint64_t>{9}));
  EXPECT_TRUE(declared_blob_lengths(json::parse(R"({"blobs":[-1]})")).empty());
  EXPECT_TRUE(declared_blob_lengths(json::parse(R"({"blobs":[1.5]})")).empty());
  EXPECT_TRUE(declared_blob_lengths(json::parse(R"({"blobs":"3"})")).empty());
  EXPECT_TRUE(declared_blob_lengths(json::parse(R"({})")).empty());
  EXPECT_TRUE(declared_blob_lengths(json::parse(R"([1])")).empty());
}

TEST(Reply, ErrorsFromAWorkerRoundTrip) {
  const ReplyError e{"gl_error", "boom", "/objects/0"};
  const ReplyError back = reply_error_from_json(to_json(e));
  EXPECT_EQ(back.code, "gl_error");
  EXPECT_EQ(back.message, "boom");
  EXPECT_EQ(back.path, "/objects/0");
  EXPECT_EQ(reply_error_from_json(ReplyJson::parse("[]")).code, "internal");
}

TEST(Reply, InterfaceIsANameOrAListAndAbsentForBuiltInDraws) {
  RenderResult r;
  r.backend = "egl-surfaceless";
  EXPECT_FALSE(render_reply_body(r).fields.contains("interface"));
  r.interfaces = {"angel"};
  EXPECT_EQ(render_reply_body(r).fields["interface"], "angel");
  r.interfaces = {"lecture", "none"};
  EXPECT_EQ(render_reply_body(r).fields["interface"], ReplyJson::parse(R"(["lecture", "none"])"));
  // After the warnings, as api/PROTOCOL.md lists the fields.
  r.warnings = {"w"};
  const std::string header = dump_line(render_reply_body(r).fields);
  EXPECT_LT(header.find("\"warnings\""), header.find("\"interface\""));
}

}  // namespace
}  // namespace shadepipe::server
