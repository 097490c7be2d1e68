// parse_json_text: the checks nlohmann::json::parse does not make (depth, duplicate keys,
// overflowing numbers, UTF-8) and the locations its errors report.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include <shadepipe/json/json_text.hpp>

namespace shadepipe {
namespace {

Error parse_error(const std::string& text, const JsonLimits& limits = {}) {
  auto r = parse_json_text(text, limits);
  if (r.ok()) {
    ADD_FAILURE() << "parsed, but should not have: " << text.substr(0, 200);
    return {};
  }
  return r.error();
}

TEST(JsonText, ParsesAValue) {
  auto r = parse_json_text(R"( {"a": [1, 2.5, "x", null, true], "b": {}} )");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->at("a").size(), 5u);
  EXPECT_EQ(r->at("a").at(1).get<double>(), 2.5);
  EXPECT_TRUE(r->at("b").is_object());
}

TEST(JsonText, ParsesScalarsAtTheTop) {
  auto r = parse_json_text("42");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->get<int>(), 42);
}

TEST(JsonText, SkipsAByteOrderMark) {
  auto r = parse_json_text("\xEF\xBB\xBF{}");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->is_object());
}

TEST(JsonText, OverflowingNumberNamesItsPointer) {
  const Error e = parse_error(R"({"lights": [{"position": [1, 1e400, 0, 1]}]})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/lights/0/position/1");
  EXPECT_EQ(e.message,
            "number 1e400 at /lights/0/position/1 is not finite (it does not fit a double)");
}

TEST(JsonText, OverflowingNumberAsAnObjectMember) {
  const Error e = parse_error(R"({"camera": {"near": -1e400}})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/camera/near");
  EXPECT_NE(e.message.find("-1e400"), std::string::npos) << e.message;
}

TEST(JsonText, OverflowingNumberAtTheTop) {
  const Error e = parse_error("1e400");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "");
}

TEST(JsonText, UnderflowingNumberBecomesZero) {
  auto r = parse_json_text("[1e-400]");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->at(0).get<double>(), 0.0);
}

TEST(JsonText, HugeIntegerBecomesADouble) {
  auto r = parse_json_text("[18446744073709551616]");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->at(0).is_number_float());
}

TEST(JsonText, DuplicateKeyIsRejected) {
  const Error e = parse_error(R"({"camera": {"near": 1, "far": 10, "near": 2}})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/camera/near");
  EXPECT_EQ(e.message, "duplicate key \"near\" in the object at /camera");
}

TEST(JsonText, DuplicateKeyAtTheTop) {
  const Error e = parse_error(R"({"width": 1, "width": 2})");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/width");
}

TEST(JsonText, DuplicateKeyInsideAnArray) {
  const Error e = parse_error(R"({"objects": [{}, {"name": "a", "name": "b"}]})");
  EXPECT_EQ(e.path, "/objects/1/name");
}

TEST(JsonText, SameKeyInDifferentObjectsIsFine) {
  auto r = parse_json_text(R"([{"a": 1}, {"a": 2}, {"b": {"a": 3}}])");
  ASSERT_TRUE(r.ok()) << r.error().message;
}

TEST(JsonText, PointerTokensAreEscaped) {
  const Error e = parse_error(R"({"materials": {"a/b~c": {"x": 1, "x": 2}}})");
  EXPECT_EQ(e.path, "/materials/a~1b~0c/x");
}

TEST(JsonText, DeepNestingIsRejectedQuickly) {
  const auto start = std::chrono::steady_clock::now();
  const Error arrays = parse_error(std::string(100'000, '['));
  std::string objects;
  for (int i = 0; i < 100'000; ++i) objects += "{\"a\":";
  const Error nested_objects = parse_error(objects);
  const auto elapsed = std::chrono::steady_clock::now() - start;

  EXPECT_EQ(arrays.code, ErrorCode::limit_exceeded);
  EXPECT_NE(arrays.message.find("--max-json-depth"), std::string::npos) << arrays.message;
  // The 65th container: a pointer of 64 tokens "/0".
  EXPECT_EQ(arrays.path.size(), 64u * 2u);
  EXPECT_EQ(nested_objects.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(nested_objects.path.size(), 64u * 2u);
  // Not a timing assertion on the happy path: a generous bound that only a parser which
  // kept going (or recursed 100k deep) would miss.
  EXPECT_LT(std::chrono::duration_cast<std::chrono::seconds>(elapsed).count(), 5);
}

TEST(JsonText, DepthLimitIsExact) {
  const JsonLimits limits{.max_bytes = 1 << 20, .max_depth = 3};
  EXPECT_TRUE(parse_json_text("[[[1]]]", limits).ok());
  EXPECT_TRUE(parse_json_text(R"({"a": [{}]})", limits).ok());
  const Error e = parse_error("[[[[1]]]]", limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/0/0/0");
  const Error o = parse_error(R"({"a": [1, {"b": {"c": {}}}]})", limits);
  EXPECT_EQ(o.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(o.path, "/a/1/b");
}

TEST(JsonText, TooManyBytesIsALimit) {
  const JsonLimits limits{.max_bytes = 10, .max_depth = 64};
  EXPECT_TRUE(parse_json_text("[1,2,3,4]", limits).ok());
  const Error e = parse_error("[1,2,3,4,5]", limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "");
  EXPECT_NE(e.message.find("--max-request-bytes"), std::string::npos) << e.message;
}

TEST(JsonText, InvalidUtf8GivesTheByteOffset) {
  const Error e = parse_error("{\"name\": \"ab\xFF\"}");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.message, "request is not valid UTF-8: ill-formed byte sequence at byte offset 12");
}

TEST(JsonText, Utf8Validation) {
  EXPECT_EQ(first_invalid_utf8("plain"), 5u);
  EXPECT_EQ(first_invalid_utf8("\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"), 11u);  // é € 😀
  EXPECT_EQ(first_invalid_utf8("a\xC0\xAF"), 1u);                                // overlong '/'
  EXPECT_EQ(first_invalid_utf8("ab\xE0\x80\xAF"), 2u);                           // overlong 3-byte
  EXPECT_EQ(first_invalid_utf8("\xED\xA0\x80"), 0u);       // UTF-16 surrogate D800
  EXPECT_EQ(first_invalid_utf8("x\xF4\x90\x80\x80"), 1u);  // past U+10FFFF
  EXPECT_EQ(first_invalid_utf8("xy\xE2\x82"), 2u);         // truncated at the end
  EXPECT_EQ(first_invalid_utf8("\x80"), 0u);               // lone continuation byte
  EXPECT_EQ(first_invalid_utf8("\xF5\x80\x80\x80"), 0u);   // never a lead byte
}

TEST(JsonText, ValidUtf8Passes) {
  auto r = parse_json_text("{\"name\": \"caf\xC3\xA9 \xF0\x9F\x98\x80\"}");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->at("name").get<std::string>(), "caf\xC3\xA9 \xF0\x9F\x98\x80");
}

TEST(JsonText, MalformedJsonGivesThePosition) {
  const Error e = parse_error("[1, 2,]");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "");
  EXPECT_TRUE(e.message.starts_with("malformed JSON: parse error at line 1, column 7"))
      << e.message;
  EXPECT_NE(e.message.find("(byte offset 6)"), std::string::npos) << e.message;
  EXPECT_EQ(e.message.find("[json.exception"), std::string::npos) << e.message;
}

TEST(JsonText, TrailingTextIsRejected) {
  EXPECT_EQ(parse_error("{} {}").code, ErrorCode::invalid_request);
  EXPECT_EQ(parse_error("").code, ErrorCode::invalid_request);
}

TEST(JsonText, LoneSurrogateEscapeIsRejected) {
  EXPECT_EQ(parse_error(R"(["\ud800"])").code, ErrorCode::invalid_request);
}

TEST(JsonPointer, AppendEscapes) {
  EXPECT_EQ(pointer_append("", "a"), "/a");
  EXPECT_EQ(pointer_append("/m", "a/b~"), "/m/a~1b~0");
  EXPECT_EQ(pointer_append("/m", ""), "/m/");
  EXPECT_EQ(pointer_append("/lights", std::size_t{3}), "/lights/3");
}

}  // namespace
}  // namespace shadepipe
