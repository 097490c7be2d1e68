// `shadepipe compare`: two image files (PNG, EXR, TIFF, JPEG), or one "op": "compare" request
// rendered in this process, compared with idiff's tolerances (api/COMPARE.md). PNG files are
// read by the library's PNG decoder, the others through the OpenImageIO module, loaded only
// when a file needs it.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <shadepipe/compare.hpp>
#include <shadepipe/image_codec.hpp>
#include <shadepipe/json/json_text.hpp>
#include <shadepipe/png.hpp>

#include "commands/commands.hpp"
#include "protocol/compare_report.hpp"
#include "protocol/request.hpp"
#include "protocol/shader_errors.hpp"
#include "service/argument_cursor.hpp"
#include "service/cli_options.hpp"
#include "service/exit_codes.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {

namespace {

constexpr const char* kCompareHelp =
    R"(Usage: shadepipe compare A B [options]
       shadepipe compare REQUEST.json [options]

Compares two images the way OpenImageIO's idiff does and prints the metrics (largest,
mean and per-channel absolute error, RMSE, PSNR, pixels over the fail and warn
thresholds) and a verdict. A and B are PNG, EXR, TIFF or JPEG files (told by their
contents; all but PNG need a build with OpenImageIO); alpha is read unassociated. When
both are float (EXR, or TIFF of 16 bits or more) they are compared in float, unclamped,
in their own units; otherwise both are taken to 8 bits (round(255 v), clamped) and
compared in levels. With one argument, REQUEST.json is an "op": "compare" request
(api/COMPARE.md): its candidate and reference configurations are rendered here, in this
process, and compared with the request's "tolerance" (options below override it).
Differences are per channel in [0, 1] for 8-bit images (one level is 0.00392).

Exit status: 0 pass, 6 warn, 7 fail; 1-5 as for every command (see shadepipe --help).

Tolerances (defaults are idiff's: any difference fails):
  --fail X            a pixel fails when a channel differs by more than X (default 1e-6)
  --fail-percent P    the image fails when more than P % of its pixels fail (default 0)
  --hard-fail X       the image fails when any difference exceeds X (default: none)
  --warn X            a pixel warns when a channel differs by more than X (default 1e-6)
  --warn-percent P    the image warns when more than P % warn (default 0)
  --hard-warn X       the image warns when any difference exceeds X (default: none)
  --shift N           forgive edges moved by up to N pixels (default 0, at most 4)
  --no-alpha          compare RGB only
Output:
  --diff FILE         write a diff heatmap PNG (the reference greyed where equal)
  --diff-scale X      the error drawn at full intensity (default: the largest error)
  -o, --output FILE   request mode: write the candidate image
  --reference-out FILE  request mode: write the reference image
  --json              print the metrics as one JSON object on stdout instead
  -q, --quiet         print nothing but errors
  -h, --help          this text
)";

constexpr int kExitWarn = 6;
constexpr int kExitFail = 7;

Result<std::string> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Status write_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) return make_error(ErrorCode::io_error, "cannot write " + path);
  return Ok{};
}

/// An image file read for comparison: its 8-bit image, and its float values when the file
/// holds more than 8 bits.
struct ReadImage {
  Image levels;
  std::optional<FloatImage> floats;
};

Result<ReadImage> read_image(const std::string& path, std::shared_ptr<const ImageCodec>& codec) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  const std::span<const std::uint8_t> data(reinterpret_cast<const std::uint8_t*>(bytes->data()),
                                           bytes->size());
  const auto located = [&](Error e) {
    e.message = path + ": " + e.message;
    return e;
  };
  const auto format = sniff_image_format(data);
  if (!format || *format == ImageFormat::png) {
    auto image = decode_png(data);
    if (!image) return located(image.error());
    return ReadImage{std::move(image.value()), std::nullopt};
  }
  if (!codec) {
    auto loaded = ImageCodec::load(*format);
    if (!loaded) return located(loaded.error());
    codec = std::move(loaded.value());
  }
  auto decoded = codec->decode(data);
  if (!decoded) return located(decoded.error());
  const DecodedImage& d = decoded.value();
  FloatImage f{d.width, d.height, std::vector<double>(d.rgba.begin(), d.rgba.end())};
  ReadImage out{quantize(f), std::nullopt};
  if (d.is_float || d.bits > 8) out.floats = std::move(f);
  return out;
}

int fail(const Error& e) {
  std::fprintf(stderr, "shadepipe compare: %s: %s%s%s\n", std::string(to_string(e.code)).c_str(),
               e.message.c_str(), e.path.empty() ? "" : " (at ",
               e.path.empty() ? "" : (e.path + ")").c_str());
  print_shader_failure(stderr, e);
  return exit_code_for(e.code);
}

/// Tolerance options given on the command line, applied over a request's.
struct Overrides {
  std::optional<double> fail, fail_percent, hard_fail, warn, warn_percent, hard_warn;
  std::optional<int> shift;
  bool no_alpha = false;

  void apply(CompareOptions& o) const {
    if (fail) o.fail = *fail;
    if (fail_percent) o.fail_percent = *fail_percent;
    if (hard_fail) o.hard_fail = *hard_fail;
    if (warn) o.warn = *warn;
    if (warn_percent) o.warn_percent = *warn_percent;
    if (hard_warn) o.hard_warn = *hard_warn;
    if (shift) o.shift_tolerance = *shift;
    if (no_alpha) o.compare_alpha = false;
  }
};

int finish(const CompareResult& r, const CompareOptions& o, bool json, bool quiet,
           const nlohmann::ordered_json& extra = {}) {
  if (json) {
    nlohmann::ordered_json j = {{"verdict", std::string(to_string(r.verdict))},
                                {"metrics", metrics_json(r)},
                                {"tolerance", tolerance_json(o)}};
    if (extra.is_object())
      for (const auto& [k, v] : extra.items()) j[k] = v;
    std::printf("%s\n", j.dump().c_str());
  } else if (!quiet) {
    print_report(stdout, r, o);
  }
  return r.verdict == Verdict::pass ? kExitOk : r.verdict == Verdict::warn ? kExitWarn : kExitFail;
}

/// Reads the value of a tolerance, --shift or --diff-scale: a non-negative number, the whole
/// argument in strtod's syntax.
template <class Out>
bool non_negative(ArgumentCursor& args, Out& out) {
  return args.read(out, "a non-negative number", [](std::string_view v) -> std::optional<double> {
    const std::string text(v);
    char* end = nullptr;
    const double x = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !(x >= 0.0)) return std::nullopt;
    return x;
  });
}

}  // namespace

int run_compare(std::span<char*> arguments) {
  CommonOptions common;
  Overrides over;
  std::vector<std::string> inputs;
  std::string diff_path, candidate_path, reference_path;
  double diff_scale = 0.0;
  bool json = false, quiet = false;
  ArgumentCursor args(arguments);
  while (!args.done()) {
    const std::string_view a = args.next();
    if (a == "-h" || a == "--help") {
      std::printf("%s\n%s", kCompareHelp, common_options_help().c_str());
      return kExitOk;
    } else if (a == "--fail") {
      non_negative(args, over.fail);
    } else if (a == "--fail-percent") {
      non_negative(args, over.fail_percent);
    } else if (a == "--hard-fail") {
      non_negative(args, over.hard_fail);
    } else if (a == "--warn") {
      non_negative(args, over.warn);
    } else if (a == "--warn-percent") {
      non_negative(args, over.warn_percent);
    } else if (a == "--hard-warn") {
      non_negative(args, over.hard_warn);
    } else if (a == "--shift") {
      double s = 0.0;
      if (non_negative(args, s)) over.shift = static_cast<int>(s);
    } else if (a == "--no-alpha") {
      over.no_alpha = true;
    } else if (a == "--diff") {
      if (const auto v = args.value()) diff_path = *v;
    } else if (a == "--diff-scale") {
      non_negative(args, diff_scale);
    } else if (a == "-o" || a == "--output") {
      if (const auto v = args.value()) candidate_path = *v;
    } else if (a == "--reference-out") {
      if (const auto v = args.value()) reference_path = *v;
    } else if (a == "--json") {
      json = true;
    } else if (a == "-q" || a == "--quiet") {
      quiet = true;
    } else if (parse_common_option(args, common)) {
    } else if (a.empty() || a[0] != '-') {
      inputs.emplace_back(a);
    } else {
      std::fprintf(stderr,
                   "shadepipe compare: unknown option \"%s\"; see shadepipe compare --help\n",
                   std::string(a).c_str());
      return kExitUsage;
    }
    if (args.failed()) {
      std::fprintf(stderr, "shadepipe compare: %s\n", args.error().c_str());
      return kExitUsage;
    }
  }
  if (inputs.empty() || inputs.size() > 2) {
    std::fprintf(stderr, "shadepipe compare: give two image files or one request; see --help\n");
    return kExitUsage;
  }

  if (inputs.size() == 2) {
    std::shared_ptr<const ImageCodec> codec;
    auto a = read_image(inputs[0], codec);
    if (!a) return fail(a.error());
    auto b = read_image(inputs[1], codec);
    if (!b) return fail(b.error());
    CompareOptions o;
    over.apply(o);
    auto r = a->floats && b->floats ? compare_images(*a->floats, *b->floats, o)
                                    : compare_images(a->levels, b->levels, o);
    if (!r) return fail(r.error());
    if (!diff_path.empty()) {
      auto png = encode_png(diff_heatmap(r.value(), b->levels, diff_scale));
      if (!png) return fail(png.error());
      if (auto s = write_file(diff_path, png.value()); !s) return fail(s.error());
    }
    if (!json && !quiet) std::printf("%s against %s\n", inputs[0].c_str(), inputs[1].c_str());
    return finish(r.value(), o, json, quiet);
  }

  auto text = read_file(inputs[0]);
  if (!text) return fail(text.error());
  auto doc = parse_json_text(text.value(), common.json);
  if (!doc) return fail(doc.error());
  if (doc->is_object() && !doc->contains("op")) (*doc)["op"] = "compare";
  auto request = parse_request(doc.value(), common.limits, {}, ParseContext{common.asset_root});
  if (!request) return fail(request.error());
  if (request->op != Op::compare)
    return fail(make_error(ErrorCode::invalid_request,
                           "`shadepipe compare REQUEST` takes an \"op\": \"compare\" request",
                           "/op"));
  over.apply(request->compare->tolerance);
  if (auto s = validate(request->compare->tolerance); !s) return fail(s.error());
  request->compare->heatmap = !diff_path.empty();
  if (diff_scale > 0.0) request->compare->heatmap_scale = diff_scale;
  request->compare->reference_image = !reference_path.empty();
  if (common.reference) request->backend = "reference";
  apply_shader_cache_environment(common);
  auto service = RenderService::create(common.context, true, common.renderer);
  if (!service) return fail(service.error());
  auto outcome = service.value()->compare(request.value());
  if (!outcome) return fail(outcome.error());
  const CompareOutcome& out = outcome.value();
  const std::pair<const std::string*, const std::vector<std::uint8_t>*> files[] = {
      {&candidate_path, &out.candidate.png},
      {&reference_path, &out.reference.png},
      {&diff_path, &out.heatmap}};
  for (const auto& [path, bytes] : files)
    if (!path->empty())
      if (auto s = write_file(*path, *bytes); !s) return fail(s.error());
  if (!quiet && !json) {
    for (const std::string& w : out.candidate.warnings)
      std::fprintf(stderr, "warning: %s\n", w.c_str());
    std::printf("candidate (%s, %s) against reference (%s%s%s)\n", out.candidate.backend.c_str(),
                out.candidate.profile.empty() ? "float64" : out.candidate.profile.c_str(),
                out.reference.backend.c_str(), out.reference.profile.empty() ? "" : ", ",
                out.reference.profile.c_str());
  }
  nlohmann::ordered_json extra = {{"warnings", out.candidate.warnings}};
  add_interface(extra, out.candidate.interfaces);
  return finish(out.metrics, request->compare->tolerance, json, quiet, extra);
}

}  // namespace shadepipe::server
