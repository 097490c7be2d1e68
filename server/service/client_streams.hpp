// The client side of `shadepipe serve`: every stream a client talks on (a socket, or stdin and
// stdout), its framing, the validation of what arrives, and the replies going back in order.
//
// A stream reads requests ahead of their replies (up to kPipelineWindow of them) and numbers
// them as they come. A request that passes validation leaves as a Job (job.hpp) through
// Events; everything else (a frame that cannot be read, a header that is not JSON, a request
// that fails parse_request) is answered here, in its place. Replies arrive in any order
// with their (connection, sequence) and are written in request order, so a fast reply waits
// for a slow one before it. A peer that stops reading costs only its own stream: its replies
// are buffered (up to kMaxBufferedReplies, after which its requests are no longer read),
// never waited for; a peer that is gone has its replies dropped.
//
// Access control lives here too. With a token (ServeOptions::auth_token) a socket stream's
// first message must be {"op": "auth", "token": ...} with that token; anything else is
// answered `unauthorized` and the stream is closed once that reply is written, without
// reading further (so an unauthenticated peer never gets a byte of blob data read, nor any
// worker time). A ping ({"op": "ping"} with an optional id and nothing else) is answered
// before authentication too, so that a load balancer's health check needs no token; it
// does not authenticate the stream. A socket stream that sends nothing for --idle-timeout-s while
// none of its requests is in the service is closed. stdin/stdout needs no token and never times
// out.
//
// The class does no polling and knows nothing of workers or GL: the supervisor polls the
// descriptors each_poll_fd names and calls on_ready, and hands back the replies of the Jobs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <poll.h>

#include <nlohmann/json.hpp>

#include <shadepipe/gltf.hpp>

#include "protocol/framing.hpp"
#include "protocol/reply.hpp"
#include "service/job.hpp"
#include "service/listener.hpp"
#include "service/out_queue.hpp"
#include "service/serve_log.hpp"
#include "service/serve_options.hpp"

namespace shadepipe::server {

/// Requests read ahead of their replies on one stream. Past it the supervisor stops reading
/// that stream until replies go out: a pipelining client is slowed down, never refused.
inline constexpr std::size_t kPipelineWindow = 64;
/// Reply bytes buffered for one stream before the supervisor stops reading its requests.
inline constexpr std::uint64_t kMaxBufferedReplies = std::uint64_t{16} << 20;

/// A header whose blobs are still arriving, with what the supervisor made of it.
struct PendingHeader {
  std::uint64_t seq = 0;
  Clock::time_point received;
  std::string text;
  nlohmann::json doc;
  std::optional<ReplyError> error;
  nlohmann::json id;
  double parse_ms = 0;
};

/// One client stream: a socket, or stdin and stdout.
struct ClientStream {
  std::uint64_t id = 0;
  std::string name;
  UniqueFd socket;  ///< empty for stdio
  int in_fd = -1, out_fd = -1;
  FrameReader reader;
  bool reading = true;            ///< bytes may still arrive
  bool broken = false;            ///< the peer is gone: its replies are dropped
  bool cut_by_shutdown = false;   ///< reading stopped because the service is stopping
  bool authenticated = true;      ///< false on a socket until its auth message, with a token
  bool closing = false;           ///< the service closes it once its replies are written
  Clock::time_point last_active;  ///< when bytes last came or went, for --idle-timeout-s
  std::optional<PendingHeader> pending;
  std::uint64_t next_seq = 0;  ///< sequence number of the next request read
  std::uint64_t next_out = 0;  ///< sequence number of the next reply to write
  std::size_t unanswered = 0;  ///< requests read whose reply is not yet queued for writing
  std::map<std::uint64_t, Reply> ready;  ///< replies waiting for earlier ones
  OutQueue out;

  bool is_stdio() const { return !socket; }
  /// Whether the stream is over: the peer is gone, or it ended and every reply is written.
  bool finished() const {
    if (broken) return true;
    if (unanswered != 0 || !out.empty()) return false;
    return closing || (!reading && reader.done());
  }
  /// Whether a request of it is in the service or a reply waits to be written: it is not
  /// idle then, however long it has sent nothing. (A header whose blobs are still awaited
  /// counts in `unanswered` but is waiting on the client.)
  bool busy() const { return unanswered > (pending ? 1U : 0U) || !out.empty(); }
};

/// Every client stream of the service, by id.
class ClientStreams {
 public:
  /// What the streams hand to the rest of the service. Called from within on_ready,
  /// pump_all and deliver.
  class Events {
   public:
    /// A render or compare request, read whole and validated; its reply goes to deliver().
    virtual void job(Job job) = 0;
    /// An info request; its reply goes to deliver().
    virtual void info(std::uint64_t conn, std::uint64_t seq, const nlohmann::json& id) = 0;
    /// The render workers' load, which a ping reports; the streams answer pings themselves,
    /// in their place in the stream's order. The default, no workers, suits a stream set
    /// without a pool.
    virtual ServiceLoad load() const { return {}; }
    /// The peer of `conn` is gone: no reply of it will be written.
    virtual void dropped(std::uint64_t conn) = 0;
    /// `stream` has ended: nothing more will be read from it (its requests are still
    /// answered).
    virtual void input_ended(const ClientStream& stream) = 0;

   protected:
    ~Events() = default;
  };

  /// Uses options.max_header_bytes and options.common (json, limits, asset_root) for what
  /// arrives, and options.quiet for the log. `events` must outlive the streams.
  ClientStreams(const ServeOptions& options, Events& events);

  /// Adds a stream on an accepted, non-blocking socket, named "LISTENER client ID" in the
  /// log. Returns its id.
  std::uint64_t open_socket(const std::string& listener, UniqueFd socket);
  /// Adds the stream "stdio", reading `in_fd` and writing `out_fd` (the process's stdin and
  /// stdout, made non-blocking where they are pipes or sockets). Returns its id.
  std::uint64_t open_stdio(int in_fd = 0, int out_fd = 1);

  /// Hands the reply of request `seq` to stream `conn`, which writes replies in order.
  /// Dropped when the stream is gone.
  void deliver(std::uint64_t conn, std::uint64_t seq, Reply reply);
  /// Whether stream `conn` is still there to write a reply to.
  bool wants_reply(std::uint64_t conn) const;

  /// Calls add(fd, events, id, output) for every descriptor to poll now: POLLIN where the
  /// stream may read (it is open, its window has room and its replies are not piling up),
  /// POLLOUT where replies wait. `output` is true for a stdout apart from its stdin.
  template <class Add>
  void each_poll_fd(Add add) const {
    for (const auto& [id, c] : streams_) {
      const bool want_in = c.reading && !c.broken && !c.closing && c.unanswered < kPipelineWindow &&
                           c.out.bytes() < kMaxBufferedReplies;
      const bool want_out = !c.broken && !c.out.empty();
      if (c.in_fd == c.out_fd) {
        const short events = static_cast<short>((want_in ? POLLIN : 0) | (want_out ? POLLOUT : 0));
        if (events) add(c.in_fd, events, id, false);
      } else {
        if (want_in) add(c.in_fd, POLLIN, id, false);
        if (want_out) add(c.out_fd, POLLOUT, id, true);
      }
    }
  }
  /// What poll() said of a descriptor each_poll_fd named: reads what arrived, writes what
  /// waits, notices a peer that is gone.
  void on_ready(std::uint64_t id, short revents, bool output);
  /// Turns the complete messages every stream has buffered into requests, while its window
  /// has room.
  void pump_all();

  /// Stops reading every stream (the service is stopping); what was read is still answered.
  void stop_reading();
  /// Closes every socket stream that is reading, not busy(), and has been silent for
  /// `idle_timeout_s` (0: never), logging each; a message it had begun is dropped.
  void close_idle(Clock::time_point now, int idle_timeout_s);
  /// When close_idle will next have a stream to close; nullopt when none can time out.
  std::optional<Clock::time_point> idle_deadline(int idle_timeout_s) const;

  /// Removes the finished streams, calling closed(stream) for each as it goes.
  template <class Closed>
  void erase_finished(Closed closed) {
    std::erase_if(streams_, [&](const auto& kv) {
      if (!kv.second.finished()) return false;
      closed(kv.second);
      if (kv.second.closing && kv.second.socket) discard_unread(kv.second.socket.get());
      return true;
    });
  }

  bool empty() const { return streams_.empty(); }
  /// How many socket streams are open (stdio does not count): --max-connections.
  std::size_t sockets() const;
  /// The stream `id`, or null when it is gone.
  const ClientStream* find(std::uint64_t id) const;

 private:
  ClientStream& add(std::string name, int in_fd, int out_fd);
  void flush(ClientStream& c);
  void mark_broken(ClientStream& c, const char* why);
  void read(ClientStream& c);
  void end_of_input(ClientStream& c);
  void pump(ClientStream& c);
  void on_header(ClientStream& c, std::string text);
  void on_message(ClientStream& c, std::vector<std::string> blobs);
  void on_failure(ClientStream& c, const FrameReader::Failure& failure);
  void on_auth(ClientStream& c, PendingHeader& p);
  void answer_ping(ClientStream& c, const PendingHeader& p);
  void refuse(ClientStream& c, std::uint64_t seq, const nlohmann::json& id, std::string why);
  /// Reads and drops what a peer sent that will never be read, so that closing the socket
  /// sends a FIN after the last reply rather than a reset that may discard it.
  static void discard_unread(int fd);

  ServeOptions options_;
  FrameLimits frame_;  ///< of a client's messages
  ServeLog log_;
  Events& events_;
  std::map<std::uint64_t, ClientStream> streams_;
  std::uint64_t next_id_ = 0;
  GltfCache gltf_cache_{8, std::size_t{128} << 20};  ///< assets validated recently
  std::vector<char> read_buffer_;
};

}  // namespace shadepipe::server
