// The compare op's fields, JSON -> CompareSpec (compare_fields.hpp). Worded plainly
// (json_reader::kPlainWording: "expected true or false at /tolerance/alpha", no hints), as
// they always have been.
#include "protocol/request/compare_fields.hpp"

#include <array>
#include <cmath>
#include <string_view>

#include <shadepipe/json/reader.hpp>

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

std::optional<CompareSpec> read_compare_fields(const json& j, bool compare) {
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
  if (const auto it = j.find("reference"); it != j.end())
    json_reader::expect_object(plain_field(*it, "/reference"));
  return spec;
}

}  // namespace request_detail
}  // namespace shadepipe::server
