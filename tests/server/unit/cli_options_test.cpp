// The argument cursor and the table of common options, without a context: each message a
// command prints for a bad value, the help text of the limits, what `info` reports and
// what a child `shadepipe serve` is given.
#include <gtest/gtest.h>

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "service/argument_cursor.hpp"
#include "service/cli_options.hpp"

namespace shadepipe::server {
namespace {

/// Arguments that outlive the span a cursor walks.
struct Argv {
  explicit Argv(std::vector<std::string> strings) : text(std::move(strings)) {
    for (std::string& s : text) pointers.push_back(s.data());
  }
  std::span<char*> span() { return pointers; }
  std::vector<std::string> text;
  std::vector<char*> pointers;
};

/// Parses `arguments` as the commands do, all of them common options; returns the first
/// error, or "" when every one parsed.
std::string parse(std::vector<std::string> arguments, CommonOptions& options) {
  Argv argv(std::move(arguments));
  ArgumentCursor args(argv.span());
  while (!args.done()) {
    const std::string_view a = args.next();
    if (!parse_common_option(args, options)) return "not common: " + std::string(a);
    if (args.failed()) return args.error();
  }
  return "";
}

std::string parse_error(std::vector<std::string> arguments) {
  CommonOptions options;
  return parse(std::move(arguments), options);
}

TEST(ArgumentCursor, WalksFlagsAndTheirValues) {
  Argv argv({"-o", "out.png", "input.json", "--quiet"});
  ArgumentCursor args(argv.span());
  ASSERT_FALSE(args.done());
  EXPECT_EQ(args.next(), "-o");
  EXPECT_EQ(args.value(), std::optional<std::string_view>("out.png"));
  EXPECT_EQ(args.flag(), "-o");
  EXPECT_EQ(args.next(), "input.json");
  EXPECT_EQ(args.next(), "--quiet");
  EXPECT_TRUE(args.done());
  EXPECT_FALSE(args.failed());
}

TEST(ArgumentCursor, AMissingValueNamesTheFlag) {
  Argv argv({"--output"});
  ArgumentCursor args(argv.span());
  args.next();
  EXPECT_EQ(args.value("a file name"), std::nullopt);
  EXPECT_EQ(args.error(), "--output needs a file name");

  Argv argv2({"--listen"});
  ArgumentCursor args2(argv2.span());
  args2.next();
  EXPECT_EQ(args2.value(), std::nullopt);
  EXPECT_EQ(args2.error(), "--listen needs a value");
}

TEST(ArgumentCursor, IntegersAreWholeDecimalArgumentsInRange) {
  for (const char* bad : {"0", "-1", "+5", " 5", "5 ", "5x", "", "0x10", "2147483648", "1e3"}) {
    Argv argv({"--workers", bad});
    ArgumentCursor args(argv.span());
    args.next();
    int n = 7;
    EXPECT_FALSE(args.integer(n, 1, "an integer of at least 1")) << bad;
    EXPECT_EQ(args.error(),
              std::string("--workers needs an integer of at least 1, got \"") + bad + "\"");
    EXPECT_EQ(n, 7) << "a bad value leaves the target alone";
  }
  Argv argv({"--max-requests", "0", "--jobs", "1000000001", "--jobs", "007"});
  ArgumentCursor args(argv.span());
  args.next();
  int n = 7;
  EXPECT_TRUE(args.integer(n, 0, "an integer of at least 0"));
  EXPECT_EQ(n, 0);
  args.next();
  EXPECT_FALSE(args.integer(n, 1, "a positive integer", 1'000'000'000));
  EXPECT_EQ(args.error(), "--jobs needs a positive integer, got \"1000000001\"");
  args.next();
  EXPECT_TRUE(args.integer(n, 1, "a positive integer", 1'000'000'000));
  EXPECT_EQ(n, 7);
}

TEST(ArgumentCursor, ReadTakesWhatItsParserMakes) {
  Argv argv({"--fail", "0.5", "--fail", "-0.5"});
  ArgumentCursor args(argv.span());
  auto parse_half = [](std::string_view v) -> std::optional<double> {
    if (v == "0.5") return 0.5;
    return std::nullopt;
  };
  std::optional<double> fail;
  args.next();
  EXPECT_TRUE(args.read(fail, "a non-negative number", parse_half));
  EXPECT_EQ(fail, 0.5);
  args.next();
  EXPECT_FALSE(args.read(fail, "a non-negative number", parse_half));
  EXPECT_EQ(args.error(), "--fail needs a non-negative number, got \"-0.5\"");
  EXPECT_EQ(fail, 0.5);
}

TEST(CommonOptions, MessagesForBadValues) {
  EXPECT_EQ(parse_error({"--max-width", "0"}), "--max-width needs a positive integer, got \"0\"");
  EXPECT_EQ(parse_error({"--max-width", "-3"}), "--max-width needs a positive integer, got \"-3\"");
  EXPECT_EQ(parse_error({"--max-width", "2147483648"}),
            "--max-width needs a positive integer, got \"2147483648\"");
  EXPECT_EQ(parse_error({"--max-triangles", "18446744073709551616"}),
            "--max-triangles needs a positive integer, got \"18446744073709551616\"");
  EXPECT_EQ(parse_error({"--max-json-depth"}), "--max-json-depth needs a value");
  EXPECT_EQ(parse_error({"--cull-hidden", "sometimes"}),
            "--cull-hidden needs auto or never, got \"sometimes\"");
  EXPECT_EQ(parse_error({"--inline-lighting", "x"}),
            "--inline-lighting needs auto, always or never, got \"x\"");
  EXPECT_EQ(parse_error({"--device", "-1"}),
            "--device needs a device index (0, 1, ...), got \"-1\"");
  EXPECT_EQ(parse_error({"--backend", "foo"}),
            "unknown backend \"foo\": choose auto, egl-device, egl-surfaceless or osmesa");
  EXPECT_EQ(parse_error({"--asset-root", ""}), "--asset-root needs a directory");
  EXPECT_EQ(parse_error({"--shader-cache", ""}), "--shader-cache needs a directory");
  EXPECT_EQ(parse_error({"--shader-cache-max-mb", "0"}),
            "--shader-cache-max-mb needs a positive integer, got \"0\"");
  EXPECT_EQ(parse_error({"--max-width=100"}), "not common: --max-width=100");
}

TEST(CommonOptions, EveryLimitParsesIntoItsMemberAndIsReportedUnderItsKey) {
  int limits = 0;
  for (const CommonOption& row : common_options()) {
    if (row.info != InfoSection::limits) continue;
    ++limits;
    CommonOptions options;
    ASSERT_EQ(parse({std::string(row.flag), "12345"}, options), "") << row.flag;
    EXPECT_EQ(row.value(options), 12345) << row.flag;
    EXPECT_EQ(limits_json(options)[std::string(row.key)], 12345) << row.flag;
    EXPECT_EQ(row.argument(options), std::optional<std::string>("12345")) << row.flag;
    for (const CommonOption& other : common_options()) {
      if (&other != &row) {
        EXPECT_EQ(other.value(options), other.value(CommonOptions{})) << other.flag;
      }
    }
  }
  EXPECT_EQ(limits, 10);
  CommonOptions options;
  ASSERT_EQ(parse({"--max-width", "100", "--max-triangles", "5", "--max-request-bytes", "9",
                   "--max-json-depth", "3"},
                  options),
            "");
  EXPECT_EQ(options.limits.max_width, 100);
  EXPECT_EQ(options.limits.max_triangles, 5u);
  EXPECT_EQ(options.json.max_bytes, 9u);
  EXPECT_EQ(options.json.max_depth, 3);
}

TEST(CommonOptions, LimitsJsonListsTheTableInOrder) {
  CommonOptions options;
  options.limits.max_width = 100;
  EXPECT_EQ(limits_json(options).dump(),
            R"({"max_width":100,"max_height":8192,"max_msaa":16,"max_triangles":8000000,)"
            R"("max_lights":64,"max_objects":4096,"max_shader_bytes":65536,)"
            R"("max_asset_bytes":268435456,"max_request_bytes":67108864,"max_json_depth":64})");
  EXPECT_EQ(limits_json(options, {{"max_header_bytes", 77}}).dump(),
            R"({"max_width":100,"max_height":8192,"max_msaa":16,"max_triangles":8000000,)"
            R"("max_lights":64,"max_objects":4096,"max_shader_bytes":65536,)"
            R"("max_asset_bytes":268435456,"max_request_bytes":67108864,)"
            R"("max_header_bytes":77,"max_json_depth":64})");
}

TEST(CommonOptions, HelpOfTheLimitsComesFromTheTable) {
  const std::string help = common_options_help();
  const std::string limits = help.substr(help.find("Limits ("));
  EXPECT_EQ(limits,
            R"(Limits (a request past one gets a limit_exceeded error naming the field):
  --max-width N       largest image width (default 8192)
  --max-height N      largest image height (default 8192)
  --max-msaa N        most MSAA samples (default 16)
  --max-triangles N   most triangles in one scene; a line or point of an inline mesh
                      counts as one (default 8000000)
  --max-lights N      most lights in one scene (default 64)
  --max-objects N     most objects in one scene (default 4096)
  --max-shader-bytes N  longest custom shader source, per stage (default 65536)
  --max-asset-bytes N  largest glTF asset, file an asset reads or texture PNG, and most
                      bytes the request's textures decode to together, 4 a pixel (default
                      268435456)
  --max-request-bytes N  largest request text (default 67108864)
  --max-json-depth N  deepest JSON nesting (default 64)
)");
  EXPECT_EQ(help.rfind("Context:\n  --backend NAME      auto (default)", 0), 0u);
}

TEST(CommonOptions, ChildArgumentsParseBackToTheSameOptions) {
  CommonOptions options;
  ASSERT_EQ(
      parse({"--backend", "osmesa", "--device", "2", "--asset-root", "/srv/assets", "--max-width",
             "100", "--max-asset-bytes", "7", "--shader-cache", "/tmp/sc", "--shader-cache-max-mb",
             "3", "--inline-lighting", "never", "--cull-hidden", "never"},
            options),
      "");
  const std::vector<std::string> args = common_arguments(options);
  EXPECT_EQ(args, (std::vector<std::string>{"--backend",
                                            "osmesa",
                                            "--device",
                                            "2",
                                            "--inline-lighting",
                                            "never",
                                            "--cull-hidden",
                                            "never",
                                            "--shader-cache",
                                            "/tmp/sc",
                                            "--shader-cache-max-mb",
                                            "3",
                                            "--asset-root",
                                            "/srv/assets",
                                            "--max-width",
                                            "100",
                                            "--max-height",
                                            "8192",
                                            "--max-msaa",
                                            "16",
                                            "--max-triangles",
                                            "8000000",
                                            "--max-lights",
                                            "64",
                                            "--max-objects",
                                            "4096",
                                            "--max-shader-bytes",
                                            "65536",
                                            "--max-asset-bytes",
                                            "7",
                                            "--max-request-bytes",
                                            "67108864",
                                            "--max-json-depth",
                                            "64"}));
  CommonOptions again;
  ASSERT_EQ(parse(args, again), "");
  EXPECT_EQ(common_arguments(again), args);
  EXPECT_EQ(renderer_json(again).dump(),
            R"({"inline_lighting":"never","cull_hidden":"never","shader_cache":"/tmp/sc"})");
}

TEST(CommonOptions, DefaultsAreLeftOutOfTheChildArgumentsWhereTheChildHasThemToo) {
  const std::vector<std::string> args = common_arguments(CommonOptions{});
  EXPECT_EQ(std::vector<std::string>(args.begin(), args.begin() + 4),
            (std::vector<std::string>{"--inline-lighting", "auto", "--cull-hidden", "auto"}));
  EXPECT_EQ(args[4], "--max-width") << "no --backend, --device, --shader-cache or --asset-root";
  CommonOptions reference;
  ASSERT_EQ(parse({"--backend", "reference"}, reference), "");
  EXPECT_EQ(common_arguments(reference)[1], "reference");
}

TEST(CommonOptions, EveryRowIsInTheHelpUnderItsHeading) {
  const std::string help = common_options_help();
  std::size_t at = 0;
  for (const CommonOption& row : common_options()) {
    const std::size_t heading = help.find(std::string(row.heading) + "\n");
    ASSERT_NE(heading, std::string::npos) << row.heading;
    const std::size_t usage =
        help.find("  " + std::string(row.flag) + " " + std::string(row.arg) + " ", at);
    ASSERT_NE(usage, std::string::npos) << row.flag;
    EXPECT_GT(usage, heading) << row.flag;
    at = usage;
  }
  EXPECT_NE(help.find("  --shader-cache-max-mb N  bound of each of the two caches (default 64)\n"),
            std::string::npos);
  EXPECT_NE(help.find("  --device N          EGL device index for egl-device (default 0; see "
                      "`shadepipe info`)\n"),
            std::string::npos);
}

}  // namespace
}  // namespace shadepipe::server
