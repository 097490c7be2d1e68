#include "protocol/compare_report.hpp"

#include <cmath>

namespace shadepipe::server {

namespace {

using ojson = nlohmann::ordered_json;

constexpr const char* kChannels[] = {"r", "g", "b", "a"};

/// Rounded to 9 significant digits: enough for any 8-bit ratio, no float noise.
double tidy(double v) {
  if (!std::isfinite(v) || v == 0.0) return v;
  const double scale = std::pow(10.0, 8 - std::floor(std::log10(std::abs(v))));
  return std::round(v * scale) / scale;
}

/// Standard base64 with padding (RFC 4648).
std::string base64(const std::string& in) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    for (int k = 3; k >= 0; --k) out.push_back(kAlphabet[(v >> (6 * k)) & 63]);
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

}  // namespace

ojson metrics_json(const CompareResult& r) {
  ojson per_channel = ojson::object();
  for (int c = 0; c < r.channels; ++c)
    per_channel[kChannels[c]] = {{"max", tidy(r.channel[c].max)},
                                 {"mean", tidy(r.channel[c].mean)}};
  return {{"width", r.width},
          {"height", r.height},
          {"channels", r.channels},
          {"max_error", tidy(r.max_error)},
          {"max_levels", static_cast<int>(std::lround(r.max_error * 255.0))},
          {"max_error_at", {{"x", r.max_x}, {"y", r.max_y}, {"channel", kChannels[r.max_channel]}}},
          {"mean_error", tidy(r.mean_error)},
          {"rmse", tidy(r.rmse)},
          {"psnr", std::isfinite(r.psnr) ? ojson(tidy(r.psnr)) : ojson(nullptr)},
          {"per_channel", per_channel},
          {"fail_pixels", r.fail_pixels},
          {"fail_percent", tidy(r.fail_percent)},
          {"warn_pixels", r.warn_pixels},
          {"warn_percent", tidy(r.warn_percent)}};
}

ojson tolerance_json(const CompareOptions& o) {
  ojson j = {{"fail", o.fail}, {"fail_percent", o.fail_percent}};
  if (std::isfinite(o.hard_fail)) j["hard_fail"] = o.hard_fail;
  j["warn"] = o.warn;
  j["warn_percent"] = o.warn_percent;
  if (std::isfinite(o.hard_warn)) j["hard_warn"] = o.hard_warn;
  j["shift"] = o.shift_tolerance;
  j["alpha"] = o.compare_alpha;
  return j;
}

CompareReplyParts compare_reply_parts(const CompareOutcome& o, const CompareSpec& spec,
                                      OutputOptions::Encoding encoding) {
  CompareReplyParts parts;
  ojson& h = parts.header;
  h["verdict"] = std::string(to_string(o.metrics.verdict));
  h["metrics"] = metrics_json(o.metrics);
  h["tolerance"] = tolerance_json(spec.tolerance);
  h["warnings"] = o.candidate.warnings;
  const auto side = [](const RenderResult& r) {
    ojson j = {{"backend", r.backend}};
    if (!r.profile.empty()) j["profile"] = r.profile;
    return j;
  };
  h["candidate"] = side(o.candidate);
  h["reference"] = side(o.reference);
  std::vector<std::pair<const char*, const std::vector<std::uint8_t>*>> images = {
      {"image", &o.candidate.png}};
  if (spec.heatmap) images.emplace_back("diff", &o.heatmap);
  if (spec.reference_image) images.emplace_back("reference", &o.reference.png);
  ojson descriptors = ojson::array();
  for (const auto& [name, bytes] : images) {
    std::string data(bytes->begin(), bytes->end());
    if (encoding == OutputOptions::Encoding::base64) {
      h[name] = base64(data);
    } else {
      descriptors.push_back({{"name", name}, {"type", "image/png"}, {"bytes", data.size()}});
      parts.blobs.push_back(std::move(data));
    }
  }
  h["blobs"] = std::move(descriptors);
  return parts;
}

RenderResult combined_stats(const CompareOutcome& o) {
  RenderResult r = o.candidate;
  const RenderStats& b = o.reference.stats;
  RenderStats& a = r.stats;
  a.scene_ms += b.scene_ms;
  a.compile_ms += b.compile_ms;
  a.upload_ms += b.upload_ms;
  a.draw_ms += b.draw_ms;
  a.readback_ms += b.readback_ms;
  a.shader_hits += b.shader_hits;
  a.shader_misses += b.shader_misses;
  a.shader_cache_hits += b.shader_cache_hits;
  a.shader_cache_misses += b.shader_cache_misses;
  a.mesh_hits += b.mesh_hits;
  a.mesh_misses += b.mesh_misses;
  a.triangles += b.triangles;
  a.inlined_draws += b.inlined_draws;
  a.hidden_triangles += b.hidden_triangles;
  r.encode_ms += o.reference.encode_ms;
  return r;
}

void print_report(std::FILE* out, const CompareResult& r, const CompareOptions& o) {
  std::fprintf(out, "  %dx%d, %d channels%s\n", r.width, r.height, r.channels,
               o.shift_tolerance > 0
                   ? (", edges may move " + std::to_string(o.shift_tolerance) + " px").c_str()
                   : "");
  std::fprintf(out, "  max error   %.6g (%ld/255) at (%d, %d) channel %s\n", r.max_error,
               std::lround(r.max_error * 255.0), r.max_x, r.max_y, kChannels[r.max_channel]);
  std::fprintf(
      out, "  mean error  %.6g   RMSE %.6g   PSNR %s\n", r.mean_error, r.rmse,
      std::isfinite(r.psnr) ? (std::to_string(r.psnr) + " dB").c_str() : "inf (identical)");
  std::fprintf(out, "  per channel max/mean:");
  for (int c = 0; c < r.channels; ++c)
    std::fprintf(out, " %s %.4g/%.4g", kChannels[c], r.channel[c].max, r.channel[c].mean);
  std::fprintf(out, "\n  over fail %.6g: %llu pixels (%.4g%%, %.4g%% allowed)\n", o.fail,
               static_cast<unsigned long long>(r.fail_pixels), r.fail_percent, o.fail_percent);
  std::fprintf(out, "  over warn %.6g: %llu pixels (%.4g%%, %.4g%% allowed)\n", o.warn,
               static_cast<unsigned long long>(r.warn_pixels), r.warn_percent, o.warn_percent);
  const char* verdict = r.verdict == Verdict::pass   ? "PASS"
                        : r.verdict == Verdict::warn ? "WARNING"
                                                     : "FAILURE";
  std::fprintf(out, "%s\n", verdict);
}

}  // namespace shadepipe::server
