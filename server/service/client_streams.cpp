#include "service/client_streams.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include <shadepipe/json/json_text.hpp>
#include "protocol/request.hpp"
#include "service/worker.hpp"

namespace shadepipe::server {

namespace {

constexpr std::size_t kReadChunk = std::size_t{1} << 16;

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
  return c;
}

std::uint64_t ClientStreams::open_socket(const std::string& listener, UniqueFd socket) {
  ClientStream& c =
      add(listener + " client " + std::to_string(next_id_), socket.get(), socket.get());
  c.socket = std::move(socket);
  return c.id;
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
  while (!c.broken && c.unanswered < kPipelineWindow && c.out.bytes() < kMaxBufferedReplies) {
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
  c.reader.expect_blobs(p.error ? std::vector<std::uint64_t>{} : declared_blob_lengths(p.doc));
  p.text = std::move(text);
  p.parse_ms = ms_between(p.received, Clock::now());
  c.pending = std::move(p);
}

void ClientStreams::on_message(ClientStream& c, std::vector<std::string> blobs) {
  PendingHeader p = std::move(*c.pending);
  c.pending.reset();
  if (p.error) {
    deliver(c.id, p.seq, error_reply(p.id, *p.error));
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

}  // namespace shadepipe::server
