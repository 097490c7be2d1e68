// The compare op's fields, JSON -> CompareSpec (compare_fields.hpp). Worded plainly
// (json_reader::kPlainWording: "expected true or false at /tolerance/alpha", no hints), as
// they always have been.
#include "protocol/request/compare_fields.hpp"

#include <array>
#include <cmath>
#include <string_view>

#include <shadepipe/asset_file.hpp>
#include <shadepipe/image_codec.hpp>
#include <shadepipe/json/reader.hpp>

#include "protocol/request.hpp"

namespace shadepipe::server {

namespace {

using json_reader::Field;
using json_reader::Fields;
using json_reader::invalid;
using json_reader::kPlainWording;
using json_reader::plain_field;
using nlohmann::json;
using namespace std::string_view_literals;

constexpr std::array kToleranceFields{"fail"sv,         "fail_percent"sv, "hard_fail"sv, "warn"sv,
                                      "warn_percent"sv, "hard_warn"sv,    "shift"sv,     "alpha"sv};
constexpr std::array kHeatmapFields{"scale"sv};
constexpr std::array kReferenceImageFields{"image"sv};
constexpr std::array kImageSourceFields{"blob"sv, "file"sv};

/// "reference": {"image": {"blob": N} | {"file": PATH}}: the file's bytes, checked up to their
/// signature (the worker decodes them) and against --max-asset-bytes.
void read_reference_file(const Field& reference, const RequestLimits& limits,
                         std::span<const std::span<const std::uint8_t>> blobs,
                         const ParseContext& context, CompareSpec& spec) {
  const Fields outer(reference, kReferenceImageFields);
  const Field image = outer["image"];
  const Fields in(image, kImageSourceFields);
  const Field blob = in["blob"];
  const Field file = in["file"];
  if ((blob && file) || (!blob && !file))
    invalid(image.path +
                " needs one of \"blob\" (a blob's index) or \"file\" (a path beneath "
                "the server's asset root)",
            image.path);
  const std::string note = " (the server's --max-asset-bytes)";
  std::vector<std::uint8_t> bytes;
  if (blob) {
    spec.reference_file_path = blob.path;
    const double index = json_reader::number(blob);
    if (std::floor(index) != index || index < 0 || index >= static_cast<double>(blobs.size()))
      invalid(blob.path + " is " + blob.dump() + ", but the message carries " +
                  std::to_string(blobs.size()) + " blob(s)",
              blob.path);
    const auto b = blobs[static_cast<std::size_t>(index)];
    if (b.size() > limits.max_asset_bytes)
      json_reader::fail(ErrorCode::limit_exceeded,
                        "the reference image of " + blob.path + " is " + std::to_string(b.size()) +
                            " bytes, over the limit of " + std::to_string(limits.max_asset_bytes) +
                            note,
                        blob.path);
    bytes.assign(b.begin(), b.end());
  } else {
    spec.reference_file_path = file.path;
    if (!file->is_string()) json_reader::wrong_type(file, "a path (a string)");
    const std::string relative = file->get<std::string>();
    if (context.asset_root.empty())
      json_reader::fail(ErrorCode::asset_denied,
                        file.path +
                            ": file references are refused: the server has no asset "
                            "root (--asset-root DIR); attach the image as a blob",
                        file.path);
    auto read = read_asset_file(context.asset_root, relative, limits.max_asset_bytes);
    if (!read)
      json_reader::fail(read.error().code,
                        "the reference image " + file.path + ": " + read.error().message,
                        file.path);
    bytes = std::move(read.value());
  }
  const auto format = sniff_image_format(bytes);
  if (!format)
    json_reader::fail(
        ErrorCode::image_decode,
        spec.reference_file_path + ": the reference image is not a PNG, EXR, TIFF or JPEG file",
        spec.reference_file_path);
  if (*format != ImageFormat::png && !image_codec_built())
    json_reader::fail(ErrorCode::unsupported_format,
                      spec.reference_file_path + ": a " + std::string(to_string(*format)) +
                          " reference image needs OpenImageIO, which this build leaves out",
                      spec.reference_file_path);
  spec.reference_file = std::move(bytes);
}

CompareOptions parse_tolerance(const Field& f) {
  const Fields in(f, kToleranceFields);
  CompareOptions o;
  const auto read = [&](std::string_view key, double& target) {
    if (const Field v = in[key]) target = json_reader::number(v);
  };
  read("fail", o.fail);
  read("fail_percent", o.fail_percent);
  read("hard_fail", o.hard_fail);
  read("warn", o.warn);
  read("warn_percent", o.warn_percent);
  read("hard_warn", o.hard_warn);
  if (const Field v = in["shift"]) {
    const double x = json_reader::number(v);
    if (std::floor(x) != x || x < 0 || x > kMaxShiftTolerance)
      invalid(v.path + " must be a whole number of pixels from 0 to " +
                  std::to_string(kMaxShiftTolerance),
              v.path);
    o.shift_tolerance = static_cast<int>(x);
  }
  if (const Field v = in["alpha"]) o.compare_alpha = json_reader::boolean(v);
  if (auto s = validate(o); !s) invalid(s.error().message, f.path + s.error().path);
  return o;
}

void strip_shaders(json& request) {
  request.erase("shaders");
  if (auto it = request.find("objects"); it != request.end() && it->is_array())
    for (json& o : *it)
      if (o.is_object()) o.erase("shaders");
}

}  // namespace

json reference_request(const json& j) {
  json ref = j;
  for (const char* key : {"id", "op", "reference", "tolerance", "heatmap", "reference_image"})
    ref.erase(key);
  if (const auto it = j.find("reference"); it != j.end())
    ref.merge_patch(*it);
  else
    strip_shaders(ref);
  return ref;
}

namespace request_detail {

std::optional<CompareSpec> read_compare_fields(const json& j, bool compare,
                                               const RequestLimits& limits,
                                               std::span<const std::span<const std::uint8_t>> blobs,
                                               const ParseContext& context) {
  if (!compare) {
    for (const char* key : kCompareFields)
      if (j.contains(key))
        invalid(std::string("\"") + key + "\" belongs to \"op\": \"compare\"",
                std::string("/") + key);
    return std::nullopt;
  }
  CompareSpec spec;
  if (const auto it = j.find("tolerance"); it != j.end())
    spec.tolerance = parse_tolerance(plain_field(*it, "/tolerance"));
  if (const auto it = j.find("heatmap"); it != j.end()) {
    if (it->is_boolean()) {
      spec.heatmap = it->get<bool>();
    } else {
      const Fields in(plain_field(*it, "/heatmap"), kHeatmapFields);
      spec.heatmap = true;
      if (const Field scale = in["scale"]) {
        spec.heatmap_scale = json_reader::number(scale);
        if (!(spec.heatmap_scale > 0.0 && spec.heatmap_scale <= 1.0))
          invalid("/heatmap/scale must be in (0, 1], an error in [0, 1] units", "/heatmap/scale");
      }
    }
  }
  if (const auto it = j.find("reference_image"); it != j.end())
    spec.reference_image = json_reader::boolean(plain_field(*it, "/reference_image"));
  if (const auto it = j.find("reference"); it != j.end()) {
    const Field reference = plain_field(*it, "/reference");
    json_reader::expect_object(reference);
    if (it->contains("image")) read_reference_file(reference, limits, blobs, context, spec);
  }
  return spec;
}

}  // namespace request_detail
}  // namespace shadepipe::server
