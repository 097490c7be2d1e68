// Replies of the protocol (api/PROTOCOL.md, api/schema/reply.schema.json), and the one place
// where errors become replies.
//
// Errors come from four places: the framing (a header over the limit, a stream cut short),
// the header's text (not UTF-8, not JSON), the request layer and the render library
// (shadepipe::Error), and the supervisor itself (overloaded, timeout, worker_crashed,
// unauthorized). Each
// is turned into a ReplyError here, with the protocol's stable code, so that a code never
// changes spelling depending on which layer noticed the problem.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>

#include "protocol/framing.hpp"
#include "protocol/render_result.hpp"
#include "protocol/request.hpp"

namespace shadepipe::server {

/// Reply headers keep their keys in the order written ("id" and "ok" first), for people
/// reading a transcript; the order carries no meaning.
using ReplyJson = nlohmann::ordered_json;

/// Protocol error codes that only the service raises (the library's come from ErrorCode).
enum class ServiceError {
  invalid_json,    ///< the header is not JSON, or not a JSON object
  invalid_utf8,    ///< the header is not well-formed UTF-8
  overloaded,      ///< the queue is full (--max-queue) or --max-connections are open
  unauthorized,    ///< a connection's first message was not an auth with the right token
  timeout,         ///< the render passed --timeout-ms; its worker was stopped
  worker_crashed,  ///< the worker died while rendering this request
  internal,        ///< a bug: please report it
};

/// The protocol spelling of a code, e.g. "worker_crashed".
std::string_view to_string(ServiceError code);

/// An error as a reply carries it: {"code", "message", "path"} (path omitted when empty),
/// plus `detail`'s members where a code has more to say (shader_compile: "stage",
/// "errors", "log"; api/SHADERS.md).
struct ReplyError {
  std::string code;
  std::string message;
  std::string path;
  ReplyJson detail = ReplyJson::object();
};

/// A library or request-layer error.
ReplyError reply_error(const Error& error);
/// An error the service raised itself.
ReplyError reply_error(ServiceError code, std::string message, std::string path = {});
/// A message the framing could not deliver.
ReplyError reply_error(const FrameReader::Failure& failure);
/// An error of parse_json_text on a header line: malformed JSON becomes invalid_json,
/// invalid UTF-8 invalid_utf8; limits stay limit_exceeded.
ReplyError header_error(const Error& error);

ReplyJson to_json(const ReplyError& error);
/// The inverse of to_json, for errors a worker sends; anything malformed becomes internal.
ReplyError reply_error_from_json(const ReplyJson& j);

/// A reply ready to write: the header line (with its "\n") and the blobs that follow it.
struct Reply {
  std::string header;
  std::vector<std::string> blobs;
  std::uint64_t size() const;
};

/// Serialises a header as one line. Strings that are not UTF-8 (a driver's log, say) have
/// their bad bytes replaced, so a reply is always valid JSON.
std::string dump_line(const ReplyJson& header);

/// A reply before it is serialised: its header and the blobs that follow it.
struct ReplyMessage {
  ReplyJson header;
  std::vector<std::string> blobs;
};

/// {"id": id, "ok": false, "error": {...}}, as a header.
ReplyJson error_header(const ReplyJson& id, const ReplyError& error);
/// error_header, serialised.
Reply error_reply(const ReplyJson& id, const ReplyError& error);

/// What the supervisor adds to a worker's stats: its own phases.
struct SupervisorTimings {
  double parse_ms = 0;  ///< UTF-8 check, JSON parse and request validation in the supervisor
  double queue_ms = 0;  ///< from the request's arrival until a worker took it
  double total_ms = 0;  ///< from the request's arrival until its reply was ready
};

/// What the accuracy model chose, as the reply's "stats"."accuracy" (api/PROTOCOL.md).
ReplyJson accuracy_json(const AccuracyPlan& plan);

/// The render library's stats and the worker's encode and parse times, as the "stats"
/// object of a reply (without the supervisor's phases). With several results (a compare
/// renders two scenes) the phases and counts are summed; "accuracy" is added where a
/// result has a plan.
ReplyJson worker_stats_json(std::initializer_list<const RenderResult*> results, double parse_ms,
                            long worker_pid);

/// The images a reply carries, by name ("image", "heatmap", "reference"), in order.
struct ReplyImage {
  std::string name;
  std::string png;  ///< the encoded bytes, of `type`
  std::string type = "image/png";
};

/// What a worker makes of a render or a compare, before the service adds "id", "ok",
/// "blobs" and "stats": the reply's fields in order, and its images in order.
struct ReplyBody {
  ReplyJson fields;
  std::vector<ReplyImage> images;
};

/// Sets "interface" (RenderResult::interfaces): the one name, or the list of them; nothing
/// when there are none (built-in draws only).
void add_interface(ReplyJson& fields, const std::vector<std::string>& interfaces);

/// A render's body: {"width", "height", "backend", "profile" (when any), "warnings" (when
/// any), "interface" (custom shaders only: a name, or a list when the objects' programs
/// differ), "format" (when not "png")} and the image.
ReplyBody render_reply_body(const RenderResult& result);

/// A render's or a compare's success reply. `result` is the worker's result header: its
/// "fields" (width, height, backend, and for compare verdict, metrics, ...) are copied in
/// order, and its "stats" completed with the supervisor's timings. The images go after the
/// header as blobs, or with Encoding::base64 into the header, each under its own name as
/// {"type": "image/png", "base64": ...}, with "blobs": [].
ReplyMessage success_message(const ReplyJson& id, const ReplyJson& result,
                             std::vector<ReplyImage> images, OutputOptions::Encoding encoding,
                             const SupervisorTimings& timings);
/// success_message, serialised.
Reply success_reply(const ReplyJson& id, const ReplyJson& result, std::vector<ReplyImage> images,
                    OutputOptions::Encoding encoding, const SupervisorTimings& timings);

/// The info reply: `fields` (version, backend, GL strings, limits, workers, pid) plus id/ok.
Reply info_reply(const ReplyJson& id, const ReplyJson& fields);

/// The reply to an accepted auth message: {"id", "ok": true, "auth": "ok", "blobs": []},
/// or "auth": "not_required" on a stream that needs no token (stdin/stdout, a service
/// without --auth-token-file), where any token is accepted.
Reply auth_reply(const ReplyJson& id, bool token_required);

/// What a ping reports of the service's render workers (api/PROTOCOL.md, "ping").
struct ServiceLoad {
  int workers = 0;         ///< live render workers (starting, idle or busy)
  int free_workers = 0;    ///< of them, idle: a request sent now starts at once
  std::size_t queued = 0;  ///< requests waiting for a worker
};

/// The reply to a ping: {"id", "ok": true, "pong": true, "workers", "free_workers",
/// "queued", "blobs": []}.
Reply ping_reply(const ReplyJson& id, const ServiceLoad& load);

/// The blob lengths a header declares in "blobs": byte counts ([N, ...], as in requests and
/// the worker channel) or reply descriptors ([{"bytes": N, ...}, ...]). Empty when the field
/// is absent or malformed: the request layer then reports the problem with its path.
std::vector<std::uint64_t> declared_blob_lengths(const nlohmann::json& header);
std::vector<std::uint64_t> declared_blob_lengths(const ReplyJson& header);

/// Standard base64 (RFC 4648, with padding).
std::string base64_encode(std::string_view bytes);

}  // namespace shadepipe::server
