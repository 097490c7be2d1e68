#include "service/client_streams.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

#include <shadepipe/json/json_text.hpp>
#include "protocol/request.hpp"
#include "service/access_token.hpp"
#include "service/worker.hpp"

namespace shadepipe::server {

namespace {

constexpr std::size_t kReadChunk = std::size_t{1} << 16;

/// A ping as an unauthenticated stream may send it: {"op": "ping"}, an optional "id", no
/// other field (so no blobs).
bool is_bare_ping(const nlohmann::json& doc) {
  if (!doc.is_object()) return false;
  const auto op = doc.find("op");
  if (op == doc.end() || *op != "ping") return false;
  for (const auto& [key, value] : doc.items())
    if (key != "op" && key != "id") return false;
  return true;
}

}  // namespace

ClientStreams::ClientStreams(const ServeOptions& options, Events& events)
    : options_(options),
      frame_{options.max_header_bytes, options.common.json.max_bytes},
      log_(options.quiet),
      events_(events),
      read_buffer_(kReadChunk) {}

ClientStream& ClientStreams::add(std::string name, int in_fd, int out_fd) {
  const std::uint64_t id = next_id_++;
  ClientStream& c = streams_[id];
  c.id = id;
  c.name = std::move(name);
  c.in_fd = in_fd;
  c.out_fd = out_fd;
  c.reader = FrameReader(frame_);
  c.last_active = Clock::now();
  return c;
}

std::uint64_t ClientStreams::open_socket(const std::string& listener, UniqueFd socket) {
  ClientStream& c =
      add(listener + " client " + std::to_string(next_id_), socket.get(), socket.get());
  c.socket = std::move(socket);
  c.authenticated = options_.auth_token.empty();
  return c.id;
}

std::size_t ClientStreams::sockets() const {
  return static_cast<std::size_t>(std::count_if(
      streams_.begin(), streams_.end(), [](const auto& kv) { return !kv.second.is_stdio(); }));
}

std::uint64_t ClientStreams::open_stdio(int in_fd, int out_fd) {
  return add("stdio", in_fd, out_fd).id;
}

const ClientStream* ClientStreams::find(std::uint64_t id) const {
  auto it = streams_.find(id);
  return it == streams_.end() ? nullptr : &it->second;
}

bool ClientStreams::wants_reply(std::uint64_t conn) const {
  const ClientStream* c = find(conn);
  return c != nullptr && !c->broken;
}

// ---- replies -----------------------------------------------------------------------

void ClientStreams::deliver(std::uint64_t conn, std::uint64_t seq, Reply reply) {
  auto it = streams_.find(conn);
  if (it == streams_.end() || it->second.broken) return;
  ClientStream& c = it->second;
  c.last_active = Clock::now();
  c.ready.emplace(seq, std::move(reply));
  for (auto next = c.ready.find(c.next_out); next != c.ready.end();
       next = c.ready.find(c.next_out)) {
    c.out.push(std::move(next->second.header));
    for (std::string& blob : next->second.blobs) c.out.push(std::move(blob));
    c.ready.erase(next);
    ++c.next_out;
    --c.unanswered;
  }
  flush(c);
}

void ClientStreams::flush(ClientStream& c) {
  if (c.broken || c.out.empty()) return;
  if (c.out.flush(c.out_fd) == OutQueue::Status::broken) mark_broken(c, std::strerror(errno));
}

/// The peer is gone (a write failed): drop what was meant for it, and its queued work.
void ClientStreams::mark_broken(ClientStream& c, const char* why) {
  if (c.broken) return;
  log_("%s went away (%s); dropping %zu unanswered requests", c.name.c_str(), why, c.unanswered);
  c.broken = true;
  c.reading = false;
  c.out.clear();
  c.ready.clear();
  events_.dropped(c.id);
}

// ---- reading requests --------------------------------------------------------------

void ClientStreams::on_ready(std::uint64_t id, short revents, bool output) {
  auto it = streams_.find(id);
  if (it == streams_.end()) return;
  ClientStream& c = it->second;
  c.last_active = Clock::now();
  const bool in = !output && (revents & (POLLIN | POLLHUP | POLLERR));
  if (in && c.reading) read(c);
  if (revents & POLLOUT) flush(c);
  if (output && (revents & (POLLERR | POLLHUP)) && !(revents & POLLOUT))
    mark_broken(c, "its output was closed");
  if (revents & POLLNVAL) mark_broken(c, "its descriptor is not open");
}

void ClientStreams::read(ClientStream& c) {
  for (int i = 0; i < 4 && c.reading; ++i) {
    const ssize_t n = ::read(c.in_fd, read_buffer_.data(), read_buffer_.size());
    if (n > 0) {
      c.reader.feed({read_buffer_.data(), static_cast<std::size_t>(n)});
      if (static_cast<std::size_t>(n) < read_buffer_.size()) break;
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    const bool reset = n < 0 && errno == ECONNRESET;
    end_of_input(c);
    if (reset) mark_broken(c, "connection reset");
    break;
  }
}

void ClientStreams::end_of_input(ClientStream& c) {
  c.reading = false;
  c.reader.finish();
  events_.input_ended(c);
}

void ClientStreams::stop_reading() {
  for (auto& [id, c] : streams_) {
    if (!c.reading) continue;
    c.reading = false;
    c.cut_by_shutdown = true;
    c.reader.finish();
  }
}

void ClientStreams::pump_all() {
  for (auto& [id, c] : streams_) pump(c);
}

/// Takes complete messages from the stream's buffer while its window has room.
void ClientStreams::pump(ClientStream& c) {
  while (!c.broken && !c.closing && c.unanswered < kPipelineWindow &&
         c.out.bytes() < kMaxBufferedReplies) {
    auto event = c.reader.next();
    if (!event) return;
    if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
      on_header(c, std::move(h->text));
    } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
      on_message(c, std::move(m->blobs));
    } else {
      on_failure(c, std::get<FrameReader::Failure>(*event));
    }
  }
}

void ClientStreams::on_header(ClientStream& c, std::string text) {
  PendingHeader p;
  p.seq = c.next_seq++;
  ++c.unanswered;
  p.received = Clock::now();
  if (const std::size_t bad = first_invalid_utf8(text); bad != text.size()) {
    p.error = reply_error(ServiceError::invalid_utf8,
                          "the header line is not valid UTF-8: ill-formed byte sequence at "
                          "byte offset " +
                              std::to_string(bad) + " of the line");
  } else if (auto doc = parse_json_text(text, options_.common.json); !doc) {
    p.error = header_error(doc.error());
  } else if (!doc->is_object()) {
    p.error =
        reply_error(ServiceError::invalid_json,
                    std::string("a request header must be a JSON object, got ") + doc->type_name());
  } else {
    p.id = request_id(doc.value());
    p.doc = std::move(doc.value());
  }
  if (!c.authenticated) {
    // Nothing of an unauthenticated peer is read past its first header: not its blobs,
    // not another message.
    if (!p.error && is_auth_message(p.doc)) {
      on_auth(c, p);
    } else if (!p.error && is_bare_ping(p.doc)) {
      answer_ping(c, p);
    } else {
      refuse(c, p.seq, p.id,
             "this service needs a token: the first message of a connection must be "
             "{\"op\": \"auth\", \"token\": \"...\"}");
    }
    if (!c.closing) c.reader.expect_blobs({});
    return;
  }
  c.reader.expect_blobs(p.error ? std::vector<std::uint64_t>{} : declared_blob_lengths(p.doc));
  p.text = std::move(text);
  p.parse_ms = ms_between(p.received, Clock::now());
  c.pending = std::move(p);
}

void ClientStreams::on_message(ClientStream& c, std::vector<std::string> blobs) {
  // The end of an auth message, which on_header has answered already: nothing pends.
  if (!c.pending) return;
  PendingHeader p = std::move(*c.pending);
  c.pending.reset();
  if (p.error) {
    deliver(c.id, p.seq, error_reply(p.id, *p.error));
    return;
  }
  if (is_auth_message(p.doc)) {
    if (auto problem = auth_message_problem(p.doc)) {
      deliver(c.id, p.seq, error_reply(p.id, reply_error(*problem)));
    } else {
      on_auth(c, p);
    }
    return;
  }
  const auto t0 = Clock::now();
  // glTF assets are checked here too (CPU only; images are checked up to their PNG headers,
  // never decoded), so a broken asset costs no worker time. A small cache spares re-parsing
  // a model sent many times.
  auto request = parse_request(p.doc, options_.common.limits, blob_views(blobs),
                               ParseContext{options_.common.asset_root, &gltf_cache_, false});
  p.parse_ms += ms_between(t0, Clock::now());
  if (!request) {
    deliver(c.id, p.seq, error_reply(p.id, reply_error(request.error())));
    return;
  }
  if (request->op == Op::info) {
    events_.info(c.id, p.seq, p.id);
    return;
  }
  if (request->op == Op::ping) {
    answer_ping(c, p);
    return;
  }
  Job job;
  job.conn = c.id;
  job.seq = p.seq;
  job.id = std::move(p.id);
  job.header = std::move(p.text);
  job.blobs = std::move(blobs);
  job.encoding = request->output.encoding;
  job.received = p.received;
  job.parse_ms = p.parse_ms;
  events_.job(std::move(job));
}

void ClientStreams::on_failure(ClientStream& c, const FrameReader::Failure& failure) {
  if (!c.authenticated) {
    const std::uint64_t seq = c.next_seq++;
    ++c.unanswered;
    refuse(c, seq, nullptr,
           "this service needs a token, and the connection's first message could not be "
           "read (" +
               failure.message + ")");
    return;
  }
  ReplyError error = reply_error(failure);
  if (c.cut_by_shutdown && failure.code == FrameErrorCode::truncated)
    error.message =
        "the service is shutting down and stopped reading mid-message: " + error.message;
  if (failure.after_header && c.pending) {
    PendingHeader p = std::move(*c.pending);
    c.pending.reset();
    deliver(c.id, p.seq, error_reply(p.id, error));
    return;
  }
  const std::uint64_t seq = c.next_seq++;
  ++c.unanswered;
  deliver(c.id, seq, error_reply(nullptr, error));
}

// ---- access control ----------------------------------------------------------------

/// An auth message that is well formed as far as the stream's state requires: answered ok
/// when its token is right (or none is needed), else refused.
void ClientStreams::on_auth(ClientStream& c, PendingHeader& p) {
  const bool required = !options_.auth_token.empty() && !c.is_stdio();
  if (!required) {
    deliver(c.id, p.seq, auth_reply(p.id, false));
    return;
  }
  const bool well_formed = !auth_message_problem(p.doc);
  if (well_formed &&
      tokens_equal(options_.auth_token, p.doc["token"].get_ref<const std::string&>())) {
    c.authenticated = true;
    deliver(c.id, p.seq, auth_reply(p.id, true));
    return;
  }
  refuse(c, p.seq, p.id,
         well_formed ? "the token is not the service's (--auth-token-file)"
                     : "an auth message is {\"op\": \"auth\", \"token\": \"...\"}, with an "
                       "optional \"id\" and nothing else");
}

/// A ping is answered at once, from the supervisor: no worker, and no wait for one. Its
/// reply still takes its place in the stream's order, after the replies of earlier requests.
void ClientStreams::answer_ping(ClientStream& c, const PendingHeader& p) {
  deliver(c.id, p.seq, ping_reply(p.id, events_.load()));
}

/// Answers request `seq` with `unauthorized` and closes the stream once that is written.
void ClientStreams::refuse(ClientStream& c, std::uint64_t seq, const nlohmann::json& id,
                           std::string why) {
  log_("%s: unauthorized, closing it", c.name.c_str());
  c.reading = false;
  c.closing = true;
  c.pending.reset();
  deliver(c.id, seq,
          error_reply(id, reply_error(ServiceError::unauthorized,
                                      std::move(why) + "; the connection is closed")));
}

void ClientStreams::discard_unread(int fd) {
  char buffer[4096];
  for (int i = 0; i < 256; ++i) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n > 0 || (n < 0 && errno == EINTR)) continue;
    return;
  }
}

// ---- idle connections --------------------------------------------------------------

void ClientStreams::close_idle(Clock::time_point now, int idle_timeout_s) {
  if (idle_timeout_s <= 0) return;
  const auto limit = std::chrono::seconds(idle_timeout_s);
  for (auto& [id, c] : streams_) {
    if (c.is_stdio() || !c.reading || c.closing || c.broken) continue;
    if (c.busy()) {
      c.last_active = now;  // the idle clock starts when the service has nothing of it
      continue;
    }
    if (now - c.last_active < limit) continue;
    log_("%s sent nothing for %d s (--idle-timeout-s); closing it%s", c.name.c_str(),
         idle_timeout_s,
         c.pending || c.reader.buffered() ? ", with a message left unfinished" : "");
    if (c.pending) {
      c.pending.reset();
      --c.unanswered;
    }
    c.reading = false;
    c.closing = true;
  }
}

std::optional<Clock::time_point> ClientStreams::idle_deadline(int idle_timeout_s) const {
  if (idle_timeout_s <= 0) return std::nullopt;
  std::optional<Clock::time_point> first;
  for (const auto& [id, c] : streams_) {
    if (c.is_stdio() || !c.reading || c.closing || c.broken || c.busy()) continue;
    const auto at = c.last_active + std::chrono::seconds(idle_timeout_s);
    if (!first || at < *first) first = at;
  }
  return first;
}

}  // namespace shadepipe::server
