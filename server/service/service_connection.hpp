// A client's connection to a running `shadepipe serve` (or to a load balancer in front of
// several) that survives the service going away: `shadepipe client` and `grade --connect`.
//
// Renders are idempotent, so a request that got no reply may simply be sent again. The
// connection keeps every message it was given until its reply has come; when the stream
// breaks (the service was killed, stopped, or a balancer closed the connection), or the
// service says it could not take a request at all (`overloaded`, or `truncated` for a
// message this side sent whole: the service stopped reading mid-message because it is
// stopping), it connects again and resends every unanswered message in order. Replies on
// one stream come in request order (api/PROTOCOL.md), so the n-th reply answers the n-th
// unanswered message, and each message is answered exactly once to the caller: a reply
// half read when the stream broke is dropped, and its request sent again.
//
// The tries are bounded: `tries` connections in a row that bring no reply (refused, or
// lost before one reply came) and it gives up with an io_error naming the address and
// the last reason. Between tries it waits 50 ms, doubling up to 2 s.
#pragma once

#include <cstddef>
#include <deque>
#include <string>

#include <shadepipe/error.hpp>

#include "protocol/framing.hpp"
#include "protocol/reply.hpp"
#include "service/listener.hpp"

namespace shadepipe::server {

/// Connects a stream socket to "unix:PATH" or "tcp:HOST:PORT" (serve --listen's spelling;
/// an IPv6 host in brackets). Fails with io_error naming the address and the reason.
Result<UniqueFd> connect_to_service(const std::string& address);

/// Where a ResendingConnection connects, and how hard it tries.
struct ConnectOptions {
  std::string address;  ///< "unix:PATH" or "tcp:HOST:PORT"
  std::string token;    ///< sent as the first message of every connection when not empty
  int tries = 5;        ///< connections in a row without a reply before giving up (>= 1)
};

class ResendingConnection {
 public:
  explicit ResendingConnection(ConnectOptions options);

  /// Connects now, with the same retries as a lost connection, and with a token finishes
  /// the auth exchange, so that a wrong address or token fails at once.
  Status open();

  /// Queues one whole message (the header line with its "\n", then its blobs); it is
  /// written by the following next_reply calls.
  void submit(std::string message);
  /// Messages submitted whose reply has not been returned yet.
  std::size_t unanswered() const { return unanswered_.size(); }

  /// The reply to the oldest unanswered message (there must be one): writes what waits,
  /// reads, and on a lost connection connects again and resends. Fails with io_error once
  /// the tries are spent, or when the service refuses the token (no retry: it would refuse
  /// it again); the messages stay unanswered then. An `unauthorized` reply (no token given
  /// to a service that wants one) is returned as the reply of its request, and every later
  /// call fails.
  Result<ReplyMessage> next_reply();

  /// How many times a connection was lost and made again.
  int reconnects() const { return reconnects_; }

 private:
  Status reconnect();
  void lose(std::string why);
  /// A complete reply out of the bytes read so far: the reply, an error to give up with,
  /// or nothing (more bytes needed, or the connection was lost: fd_ is empty then).
  std::optional<Result<ReplyMessage>> take_reply();
  Status write_some();
  /// Writes what waits and reads what arrives, once: returns when bytes came, the
  /// connection was lost, or (with nothing to read) after writing.
  Status exchange_bytes();

  ConnectOptions options_;
  UniqueFd fd_;
  FrameReader reader_;
  ReplyJson header_;  ///< the reply whose blobs are being read
  std::deque<std::string> unanswered_;
  std::string auth_;            ///< the auth message still to write on this connection
  std::size_t auth_done_ = 0;   ///< its bytes written
  bool awaiting_auth_ = false;  ///< the next reply answers the auth message
  std::size_t written_ = 0;     ///< unanswered_ messages wholly written on this connection
  std::size_t offset_ = 0;      ///< bytes of unanswered_[written_] written
  int failures_ = 0;            ///< connections in a row that brought no reply
  int reconnects_ = 0;
  bool connected_once_ = false;
  std::string last_error_;
  std::string refused_;  ///< why the service refused this client (unauthorized); empty: not
};

}  // namespace shadepipe::server
