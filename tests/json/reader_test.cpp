// The JSON reader on its own: field tables and their hints, type messages in each wording,
// integer ranges, choices, JSON pointers with RFC 6901 escaping, and JsonFailure caught at
// an entry point.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/json/reader.hpp>

namespace shadepipe::json_reader {
namespace {

using nlohmann::json;
using namespace std::string_view_literals;

constexpr std::array kMaterialFields{"ambient"sv, "diffuse"sv, "specular"sv, "shininess"sv};

/// The Error that `read` fails with (through catch_failure, as an entry point does).
template <class F>
Error failure(F&& read) {
  auto r = catch_failure([&] {
    read();
    return Ok{};
  });
  EXPECT_FALSE(r.ok()) << "read, but should have failed";
  return r.ok() ? Error{} : r.error();
}

TEST(JsonReader, UnknownFieldWithADidYouMeanHint) {
  const json j = {{"shineness", 4}};
  const Error e = failure([&] { Fields(Field{&j, "/materials/m"}, kMaterialFields); });
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.message, "unknown field \"shineness\" at /materials/m; did you mean \"shininess\"?");
  EXPECT_EQ(e.path, "/materials/m/shineness");
}

TEST(JsonReader, UnknownFieldFarFromAllListsTheKnownOnes) {
  const json j = {{"colour", 1}};
  const Error e = failure([&] { Fields(Field{&j, ""}, kMaterialFields); });
  EXPECT_EQ(e.message,
            "unknown field \"colour\" at the top level; known fields: ambient, diffuse, specular, "
            "shininess");
  EXPECT_EQ(e.path, "/colour");
}

TEST(JsonReader, PlainWordingGivesNoHintAndQuotesKeysAsTheyAre) {
  const json j = {{"shineness", 4}, {"tab\t", 1}};
  const Error e = failure([&] {
    Fields(Field{&j, "/tolerance", &kPlainWording}, kMaterialFields);
  });
  // nlohmann's objects iterate in key order: "shineness" comes first.
  EXPECT_EQ(e.message,
            "unknown field \"shineness\" at /tolerance; known fields: ambient, diffuse, specular, "
            "shininess");
  const json k = {{"tab\t", 1}};
  EXPECT_EQ(failure([&] {
              Fields(Field{&k, "/t", &kPlainWording}, kMaterialFields);
            }).message,
            "unknown field \"tab\t\" at /t; known fields: ambient, diffuse, specular, shininess");
  EXPECT_EQ(failure([&] {
              Fields(Field{&k, "/t"}, kMaterialFields);
            }).message,
            "unknown field \"tab\\t\" at /t; known fields: ambient, diffuse, specular, shininess");
}

TEST(JsonReader, FieldsReadsKnownMembersAndEmptyFieldsForAbsentOnes) {
  const json j = {{"diffuse", {1, 0.5, 0}}, {"shininess", 8}};
  const Fields in(Field{&j, "/m"}, kMaterialFields);
  const Field shininess = in["shininess"];
  ASSERT_TRUE(shininess);
  EXPECT_EQ(shininess.path, "/m/shininess");
  EXPECT_EQ(number(shininess), 8.0);
  EXPECT_FALSE(in["ambient"]);
  EXPECT_TRUE(in.has("diffuse"));
  EXPECT_EQ(numbers(in["diffuse"], 3, 4), (std::vector<double>{1, 0.5, 0}));
}

TEST(JsonReader, TypeMessagesInEachWording) {
  const json s = "text";
  EXPECT_EQ(failure([&] {
              expect_object(Field{&s, "/camera"});
            }).message,
            "expected an object at /camera, got a string");
  EXPECT_EQ(failure([&] {
              expect_object(Field{&s, ""});
            }).message,
            "expected an object at the top level, got a string");
  EXPECT_EQ(failure([&] {
              expect_object(Field{&s, "/shaders", &kPlainWording});
            }).message,
            "expected an object at /shaders");
  const Error gltf = failure([&] { (void)number(Field{&s, "/nodes/0/mesh", &kGltfWording}); });
  EXPECT_EQ(gltf.code, ErrorCode::invalid_gltf);
  EXPECT_EQ(gltf.message, "/nodes/0/mesh: expected a number, got a string");
  EXPECT_EQ(gltf.path, "/nodes/0/mesh");
  EXPECT_EQ(failure([&] {
              expect_object(Field{&s, "", &kGltfWording});
            }).message,
            "glTF: expected an object, got a string");
  const json n = nullptr;
  EXPECT_EQ(failure([&] {
              (void)boolean(Field{&n, "/exact"});
            }).message,
            "expected true or false at /exact, got null");
  EXPECT_EQ(failure([&] {
              (void)text(Field{&n, "/name"});
            }).message,
            "expected a string at /name, got null");
}

TEST(JsonReader, NumbersMustBeFinite) {
  const json inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(failure([&] {
              (void)number(Field{&inf, "/far"});
            }).message,
            "/far is not a finite number");
  EXPECT_EQ(failure([&] {
              (void)number(Field{&inf, "/yfov", &kGltfWording});
            }).message,
            "/yfov: is not a finite number");
  const json neg = -1.5;
  EXPECT_EQ(failure([&] {
              (void)positive(Field{&neg, "/near"});
            }).message,
            "/near must be greater than 0, got -1.5");
  EXPECT_EQ(failure([&] {
              (void)non_negative(Field{&neg, "/shininess"});
            }).message,
            "/shininess must be non-negative, got -1.5");
}

TEST(JsonReader, IntegerRanges) {
  const json sixty_four = 64.0;
  EXPECT_EQ(integer(Field{&sixty_four, "/slices"}), 64);
  const json half = 64.5;
  EXPECT_EQ(failure([&] {
              (void)integer(Field{&half, "/slices"});
            }).message,
            "expected an integer at /slices, got 64.5");
  const json big = 13;
  const Error e = failure([&] { (void)integer_in(Field{&big, "/compression"}, 0, 12); });
  EXPECT_EQ(e.message, "/compression must be between 0 and 12, got 13");
  EXPECT_EQ(e.path, "/compression");
  const json huge = 1e300;
  EXPECT_EQ(integer(Field{&huge, "/x"}), std::numeric_limits<std::int64_t>::max());
  const json word = "many";
  EXPECT_EQ(failure([&] {
              (void)integer(Field{&word, "/slices"});
            }).message,
            "expected an integer at /slices, got a string");
}

TEST(JsonReader, ArrayLengths) {
  const json two = {1, 2};
  EXPECT_EQ(failure([&] {
              (void)numbers(Field{&two, "/eye"}, 3, 3);
            }).message,
            "expected an array of 3 numbers at /eye, got 2");
  EXPECT_EQ(failure([&] {
              (void)numbers(Field{&two, "/rgba"}, 3, 4);
            }).message,
            "expected an array of 3 or 4 numbers at /rgba, got 2");
  const json mixed = {1, "2", 3};
  const Error e = failure([&] { (void)number_array(Field{&mixed, "/positions"}); });
  EXPECT_EQ(e.message, "expected a number at /positions/1, got a string");
  EXPECT_EQ(e.path, "/positions/1");
}

enum class Mode { fill, line };

TEST(JsonReader, Choice) {
  constexpr std::array<Choice<Mode>, 2> kModes{{{"fill", Mode::fill}, {"line", Mode::line}}};
  const json line = "line";
  EXPECT_EQ(choice(Field{&line, "/polygon_mode"}, "polygon_mode", kModes), Mode::line);
  const json typo = "lien";
  const Error e = failure([&] {
    (void)choice(Field{&typo, "/polygon_mode"}, "polygon_mode", kModes);
  });
  EXPECT_EQ(e.message,
            "unknown polygon_mode \"lien\" at /polygon_mode (expected \"fill\" or \"line\"); did "
            "you mean \"line\"?");
  EXPECT_EQ(e.path, "/polygon_mode");
}

TEST(JsonReader, PointersEscapeTildeAndSlash) {
  // RFC 6901: "~" is written "~0" and "/" "~1", in that order of decoding.
  EXPECT_EQ(pointer_append("/materials", "a/b"), "/materials/a~1b");
  EXPECT_EQ(pointer_append("/materials", "~1"), "/materials/~01");
  const json j = {{"x/y~z", {{"bad", true}}}};
  const Fields top(Field{&j, ""}, std::array{"x/y~z"sv});
  const Field member = top["x/y~z"];
  EXPECT_EQ(member.path, "/x~1y~0z");
  const Error e = failure([&] { Fields(member, kMaterialFields); });
  EXPECT_EQ(e.path, "/x~1y~0z/bad");
  EXPECT_EQ(json(j).at(json::json_pointer(e.path)), true);
}

TEST(JsonReader, ElementPointers) {
  const json j = {0, {{"k", 1}}};
  const Field second = Field{&j, "/objects"}.element(1);
  EXPECT_EQ(second.path, "/objects/1");
  EXPECT_EQ(second->at("k"), 1);
}

TEST(JsonReader, CatchFailureReturnsTheValueOrTheError) {
  const json good = 3;
  const json bad = "three";
  const auto read = [](const json& v) {
    return catch_failure([&] { return integer_in(Field{&v, "/msaa"}, 1, 16); });
  };
  const Result<int> ok = read(good);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok.value(), 3);
  const Result<int> refused = read(bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(refused.error().message, "expected an integer at /msaa, got a string");
  // fail() chooses its own code; refuse() uses the Wording's.
  const Error limit =
      failure([] { fail(ErrorCode::limit_exceeded, "/width is over the limit", "/width"); });
  EXPECT_EQ(limit.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(limit.path, "/width");
  const Error gltf = failure([] { kGltfWording.refuse("", "the JSON does not parse"); });
  EXPECT_EQ(gltf.code, ErrorCode::invalid_gltf);
  EXPECT_EQ(gltf.message, "glTF: the JSON does not parse");
  EXPECT_EQ(gltf.path, "");
}

TEST(JsonMessages, QuotesListsAndHints) {
  EXPECT_EQ(type_name(json::array()), "an array");
  EXPECT_EQ(type_name(json(1u)), "a number");
  EXPECT_EQ(in_quotes("a\"b"), "\"a\\\"b\"");
  EXPECT_EQ(in_quotes(std::string(120, 'x')), "\"" + std::string(100, 'x') + "\"...");
  constexpr std::array<std::string_view, 3> kNames{"a", "b", "c"};
  EXPECT_EQ(quoted_list(kNames), "\"a\", \"b\" or \"c\"");
  EXPECT_EQ(edit_distance("widht", "width"), 1u);
  EXPECT_EQ(did_you_mean("widht", std::array{"width"sv, "height"sv}), "; did you mean \"width\"?");
  EXPECT_EQ(did_you_mean("zzzzzz", std::array{"width"sv}), "");
  EXPECT_EQ(format_number(2.0), "2");
  EXPECT_EQ(format_number(0.25), "0.25");
}

}  // namespace
}  // namespace shadepipe::json_reader
