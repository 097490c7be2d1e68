#include "protocol/reply.hpp"

#include "protocol/shader_errors.hpp"

#include <cmath>

namespace shadepipe::server {

using nlohmann::json;
using ojson = ReplyJson;

std::string_view to_string(ServiceError code) {
  switch (code) {
    case ServiceError::invalid_json:
      return "invalid_json";
    case ServiceError::invalid_utf8:
      return "invalid_utf8";
    case ServiceError::overloaded:
      return "overloaded";
    case ServiceError::unauthorized:
      return "unauthorized";
    case ServiceError::timeout:
      return "timeout";
    case ServiceError::worker_crashed:
      return "worker_crashed";
    case ServiceError::internal:
      return "internal";
  }
  return "internal";
}

ReplyError reply_error(const Error& error) {
  ReplyError e{std::string(to_string(error.code)), error.message, error.path};
  add_shader_failure(e.detail, error);  // stage, errors, log for shader_compile
  return e;
}

ReplyError reply_error(ServiceError code, std::string message, std::string path) {
  return {std::string(to_string(code)), std::move(message), std::move(path)};
}

ReplyError reply_error(const FrameReader::Failure& failure) {
  return {std::string(to_string(failure.code)), failure.message, {}};
}

ReplyError header_error(const Error& error) {
  // parse_json_text says invalid_request for everything that is not acceptable JSON text.
  // Malformed text (no location inside a document) is invalid_json on the wire; a document
  // that parsed but holds a repeated key or a non-finite number keeps invalid_request and
  // its JSON pointer, since the client can find and fix that field.
  if (error.code == ErrorCode::invalid_request && error.path.empty()) {
    if (error.message.find("UTF-8") != std::string::npos)
      return reply_error(ServiceError::invalid_utf8, error.message);
    return reply_error(ServiceError::invalid_json, error.message);
  }
  return reply_error(error);
}

ojson to_json(const ReplyError& error) {
  ojson j = {{"code", error.code}, {"message", error.message}};
  if (!error.path.empty()) j["path"] = error.path;
  for (const auto& [key, value] : error.detail.items()) j[key] = value;
  return j;
}

ReplyError reply_error_from_json(const ojson& j) {
  ReplyError e;
  if (j.is_object() && j.contains("code") && j["code"].is_string() && j.contains("message") &&
      j["message"].is_string()) {
    e.code = j["code"].get<std::string>();
    e.message = j["message"].get<std::string>();
    if (auto p = j.find("path"); p != j.end() && p->is_string()) e.path = p->get<std::string>();
    for (const auto& [key, value] : j.items()) {
      if (key != "code" && key != "message" && key != "path") e.detail[key] = value;
    }
    return e;
  }
  return reply_error(ServiceError::internal,
                     "a render worker sent a malformed error: " + dump_line(j).substr(0, 200));
}

std::uint64_t Reply::size() const {
  std::uint64_t n = header.size();
  for (const std::string& b : blobs) n += b.size();
  return n;
}

std::string dump_line(const ojson& header) {
  return header.dump(-1, ' ', false, ojson::error_handler_t::replace);
}

namespace {

Reply header_only(const ojson& header) {
  Reply r;
  r.header = dump_line(header);
  r.header.push_back('\n');
  return r;
}

}  // namespace

ojson error_header(const ojson& id, const ReplyError& error) {
  return {{"id", id}, {"ok", false}, {"error", to_json(error)}};
}

Reply error_reply(const ojson& id, const ReplyError& error) {
  return header_only(error_header(id, error));
}

void add_interface(ojson& fields, const std::vector<std::string>& interfaces) {
  if (interfaces.size() == 1) fields["interface"] = interfaces.front();
  if (interfaces.size() > 1) fields["interface"] = interfaces;
}

ReplyBody render_reply_body(const RenderResult& r) {
  ReplyBody body;
  body.fields = {{"width", r.width}, {"height", r.height}, {"backend", r.backend}};
  if (!r.profile.empty()) body.fields["profile"] = r.profile;
  if (!r.warnings.empty()) body.fields["warnings"] = r.warnings;
  add_interface(body.fields, r.interfaces);
  if (r.format != ImageFormat::png) body.fields["format"] = std::string(to_string(r.format));
  body.images.push_back(
      {"image", std::string(r.png.begin(), r.png.end()), std::string(mime_type(r.format))});
  return body;
}

ojson accuracy_json(const AccuracyPlan& plan) {
  // Levels to 4 significant digits and ms to 3 decimals: the model is no finer.
  auto round4 = [](double v) {
    if (v == 0.0 || !std::isfinite(v)) return v;
    const double scale = std::pow(10.0, 3 - std::floor(std::log10(std::abs(v))));
    return std::round(v * scale) / scale;
  };
  ojson objects = ojson::array();
  for (const AccuracyObjectChoice& c : plan.objects) {
    ojson o = {{"index", c.object}, {"name", c.name}, {"primitive", c.primitive}};
    if (c.primitive == "sphere" || c.primitive == "torus") {
      o["slices"] = c.slices;
      o["stacks"] = c.stacks;
    }
    if (c.primitive == "sphere") o["exact"] = c.exact;
    o["chosen"] = c.chosen;
    o["modelled"] = c.modelled;
    o["predicted_error"] = round4(c.predicted_error);
    objects.push_back(std::move(o));
  }
  return {{"budget", plan.budget},
          {"predicted_error", round4(plan.predicted_error)},
          {"met", plan.met},
          {"msaa", plan.msaa},
          {"msaa_chosen", plan.msaa_chosen},
          {"predicted_ms", std::round(plan.predicted_ms * 1000.0) / 1000.0},
          {"objects", std::move(objects)}};
}

ojson worker_stats_json(std::initializer_list<const RenderResult*> results, double parse_ms,
                        long worker_pid) {
  RenderStats sum;
  double encode_ms = 0;
  for (const RenderResult* r : results) {
    const RenderStats& s = r->stats;
    sum.scene_ms += s.scene_ms;
    sum.compile_ms += s.compile_ms;
    sum.upload_ms += s.upload_ms;
    sum.draw_ms += s.draw_ms;
    sum.readback_ms += s.readback_ms;
    sum.shader_hits += s.shader_hits;
    sum.shader_misses += s.shader_misses;
    sum.shader_cache_hits += s.shader_cache_hits;
    sum.shader_cache_misses += s.shader_cache_misses;
    sum.mesh_hits += s.mesh_hits;
    sum.mesh_misses += s.mesh_misses;
    sum.triangles += s.triangles;
    sum.inlined_draws += s.inlined_draws;
    sum.hidden_triangles += s.hidden_triangles;
    encode_ms += r->encode_ms;
  }
  ojson stats = {{"parse_ms", parse_ms},
                 {"scene_ms", sum.scene_ms},
                 {"compile_ms", sum.compile_ms},
                 {"upload_ms", sum.upload_ms},
                 {"draw_ms", sum.draw_ms},
                 {"readback_ms", sum.readback_ms},
                 {"encode_ms", encode_ms},
                 {"shader_hits", sum.shader_hits},
                 {"shader_misses", sum.shader_misses},
                 {"shader_cache_hits", sum.shader_cache_hits},
                 {"shader_cache_misses", sum.shader_cache_misses},
                 {"mesh_hits", sum.mesh_hits},
                 {"mesh_misses", sum.mesh_misses},
                 {"triangles", sum.triangles},
                 {"inlined_draws", sum.inlined_draws},
                 {"hidden_triangles", sum.hidden_triangles},
                 {"worker_pid", worker_pid}};
  for (const RenderResult* r : results)
    if (r->accuracy) {
      stats["accuracy"] = accuracy_json(*r->accuracy);
      break;
    }
  return stats;
}

ReplyMessage success_message(const ojson& id, const ojson& result, std::vector<ReplyImage> images,
                             OutputOptions::Encoding encoding, const SupervisorTimings& timings) {
  // Microseconds are as fine as these clocks mean anything; more digits are noise.
  auto ms = [](double v) { return std::round(v * 1000.0) / 1000.0; };
  const ojson worker = result.value("stats", ojson::object());
  auto worker_ms = [&](const char* key) { return worker.value(key, 0.0); };
  // Phases in the order a request goes through them. The worker parsed the request again;
  // the client sees one parse phase for both.
  ojson stats = {{"parse_ms", ms(timings.parse_ms + worker_ms("parse_ms"))},
                 {"queue_ms", ms(timings.queue_ms)}};
  for (const char* key :
       {"scene_ms", "compile_ms", "upload_ms", "draw_ms", "readback_ms", "encode_ms"}) {
    stats[key] = ms(worker_ms(key));
  }
  stats["total_ms"] = ms(timings.total_ms);
  for (const char* key :
       {"shader_hits", "shader_misses", "shader_cache_hits", "shader_cache_misses", "mesh_hits",
        "mesh_misses", "triangles", "inlined_draws", "hidden_triangles", "worker_pid"}) {
    stats[key] = worker.value(key, 0);
  }
  if (const auto accuracy = worker.find("accuracy"); accuracy != worker.end())
    stats["accuracy"] = *accuracy;

  ReplyMessage r;
  ojson& header = r.header;
  header = {{"id", id}, {"ok", true}};
  if (const auto fields = result.find("fields"); fields != result.end() && fields->is_object()) {
    for (const auto& [key, value] : fields->items()) header[key] = value;
  }
  if (encoding == OutputOptions::Encoding::base64) {
    header["blobs"] = ojson::array();
    for (const ReplyImage& image : images)
      header[image.name] = {{"type", image.type}, {"base64", base64_encode(image.png)}};
  } else {
    ojson blobs = ojson::array();
    for (ReplyImage& image : images) {
      blobs.push_back({{"name", image.name}, {"type", image.type}, {"bytes", image.png.size()}});
      r.blobs.push_back(std::move(image.png));
    }
    header["blobs"] = std::move(blobs);
  }
  header["stats"] = std::move(stats);
  return r;
}

Reply success_reply(const ojson& id, const ojson& result, std::vector<ReplyImage> images,
                    OutputOptions::Encoding encoding, const SupervisorTimings& timings) {
  ReplyMessage m = success_message(id, result, std::move(images), encoding, timings);
  Reply r;
  r.header = dump_line(m.header);
  r.header.push_back('\n');
  r.blobs = std::move(m.blobs);
  return r;
}

Reply info_reply(const ojson& id, const ojson& fields) {
  ojson header = {{"id", id}, {"ok", true}};
  for (const auto& [key, value] : fields.items()) header[key] = value;
  header["blobs"] = ojson::array();
  return header_only(header);
}

Reply auth_reply(const ojson& id, bool token_required) {
  return header_only({{"id", id},
                      {"ok", true},
                      {"auth", token_required ? "ok" : "not_required"},
                      {"blobs", ojson::array()}});
}

Reply ping_reply(const ojson& id, const ServiceLoad& load) {
  return header_only({{"id", id},
                      {"ok", true},
                      {"pong", true},
                      {"workers", load.workers},
                      {"free_workers", load.free_workers},
                      {"queued", load.queued},
                      {"blobs", ojson::array()}});
}

namespace {

template <class Json>
std::vector<std::uint64_t> blob_lengths(const Json& header) {
  std::vector<std::uint64_t> lengths;
  if (!header.is_object()) return {};
  const auto it = header.find("blobs");
  if (it == header.end() || !it->is_array()) return {};
  for (const Json& b : *it) {
    const Json* n = &b;
    if (b.is_object()) {
      const auto bytes = b.find("bytes");
      if (bytes == b.end()) return {};
      n = &*bytes;
    }
    if (n->is_number_unsigned()) {
      lengths.push_back(n->template get<std::uint64_t>());
    } else if (const double d = n->is_number_float() ? n->template get<double>() : -1.0;
               d >= 0 && d < 0x1p53 && d == std::floor(d)) {
      lengths.push_back(static_cast<std::uint64_t>(d));  // 5.0 is a count too
    } else {
      return {};
    }
  }
  return lengths;
}

}  // namespace

std::vector<std::uint64_t> declared_blob_lengths(const json& header) {
  return blob_lengths(header);
}

std::vector<std::uint64_t> declared_blob_lengths(const ojson& header) {
  return blob_lengths(header);
}

std::string base64_encode(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  auto byte = [&](std::size_t k) {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[k]));
  };
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = byte(i) << 16 | byte(i + 1) << 8 | byte(i + 2);
    out.push_back(kAlphabet[v >> 18 & 63]);
    out.push_back(kAlphabet[v >> 12 & 63]);
    out.push_back(kAlphabet[v >> 6 & 63]);
    out.push_back(kAlphabet[v & 63]);
  }
  if (const std::size_t rest = bytes.size() - i; rest > 0) {
    std::uint32_t v = byte(i) << 16;
    if (rest == 2) v |= byte(i + 1) << 8;
    out.push_back(kAlphabet[v >> 18 & 63]);
    out.push_back(kAlphabet[v >> 12 & 63]);
    out.push_back(rest == 2 ? kAlphabet[v >> 6 & 63] : '=');
    out.push_back('=');
  }
  return out;
}

}  // namespace shadepipe::server
