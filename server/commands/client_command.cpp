// `shadepipe client ADDR`: pipes the requests on stdin to a running service (or a load
// balancer in front of several) and writes the replies to stdout, in request order, each
// request answered exactly once even when the service dies under it: a lost connection is
// made again and the requests that got no reply are sent again (renders are idempotent;
// service_connection.hpp). This file reads the command line and moves bytes between stdin,
// the connection and stdout.
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <variant>

#include "commands/commands.hpp"
#include "protocol/framing.hpp"
#include "protocol/reply.hpp"
#include "service/access_token.hpp"
#include "service/argument_cursor.hpp"
#include "service/exit_codes.hpp"
#include "service/service_connection.hpp"

namespace shadepipe::server {

namespace {

constexpr const char* kClientHelp =
    R"(Usage: shadepipe client unix:PATH|tcp:HOST:PORT [options] < REQUESTS > REPLIES

Sends the requests on stdin (framed as in api/PROTOCOL.md: one line of JSON each, then
the blobs its "blobs" lists; `jq -c` compacts a file of them) to the service at the
address, pipelined, and writes each reply to stdout as the service frames it, header line
then blobs, in request order.

When the connection is lost (the service was killed or stopped, a load balancer closed
it) or the service did not take a request (overloaded, or a request cut off because it
was stopping), the client connects again and sends every request that got no reply once
more: each request is answered exactly once, in order. Renders are idempotent, so a
resent request renders the same bytes. After --tries connections in a row that bring no
reply it gives up: the error names the address and the last reason, and the requests
left are counted on stderr.

Options:
  --tries N           connections in a row without a reply before giving up (default 5;
                      between tries it waits 50 ms, doubling up to 2 s)
  --window N          requests sent ahead of their replies (default 16, at most 64: the
                      service reads a stream at most 64 requests ahead)
  --auth-token-file FILE  the service's token, sent first on every connection
  -q, --quiet         no log line on stderr but errors
  -h, --help          this text

Exit status: 0 when every request was answered (error replies included), 2 for a bad
command line, 5 when the service could not be reached within --tries (or refused the
token) or stdin ended inside a message.
)";

}  // namespace

int run_client(std::span<char*> arguments) {
  ConnectOptions connect;
  std::string token_file;
  int window = 16;
  bool quiet = false;
  ArgumentCursor args(arguments);
  while (!args.done()) {
    const std::string_view a = args.next();
    if (a == "-h" || a == "--help") {
      std::fputs(kClientHelp, stdout);
      return kExitOk;
    } else if (a == "--tries") {
      args.integer(connect.tries, 1, "an integer of at least 1");
    } else if (a == "--window") {
      args.integer(window, 1, "an integer from 1 to 64", 64);
    } else if (a == "--auth-token-file") {
      if (const auto v = args.value("a file name")) token_file = *v;
    } else if (a == "-q" || a == "--quiet") {
      quiet = true;
    } else if (!a.starts_with("-") && connect.address.empty()) {
      connect.address = a;
    } else {
      std::fprintf(stderr,
                   "shadepipe client: unexpected argument \"%s\"; see shadepipe client --help\n",
                   std::string(a).c_str());
      return kExitUsage;
    }
    if (args.failed()) {
      std::fprintf(stderr, "shadepipe client: %s\n", args.error().c_str());
      return kExitUsage;
    }
  }
  if (connect.address.empty()) {
    std::fprintf(stderr, "shadepipe client: give the address: unix:PATH or tcp:HOST:PORT\n");
    return kExitUsage;
  }
  if (!connect.address.starts_with("unix:") && !connect.address.starts_with("tcp:")) {
    std::fprintf(stderr,
                 "shadepipe client: the address is unix:PATH or tcp:HOST:PORT, not \"%s\"\n",
                 connect.address.c_str());
    return kExitUsage;
  }
  if (!token_file.empty()) {
    auto token = read_token_file(token_file);
    if (!token) {
      std::fprintf(stderr, "shadepipe client: %s\n", token.error().message.c_str());
      return token.error().code == ErrorCode::invalid_request ? kExitUsage : kExitIo;
    }
    connect.token = std::move(token.value());
  }

  ResendingConnection service(connect);
  if (auto opened = service.open(); !opened) {
    std::fprintf(stderr, "shadepipe client: %s\n", opened.error().message.c_str());
    return kExitIo;
  }

  // Requests are passed on as they came; the service checks them (and answers what is
  // wrong). The reader only needs the blob lengths to know where a message ends.
  FrameReader in(FrameLimits{std::numeric_limits<std::size_t>::max(),
                             std::numeric_limits<std::uint64_t>::max()});
  std::string header;
  bool input_done = false;
  std::string input_error;
  std::size_t requests = 0, replies = 0;
  char chunk[1 << 16];

  // Takes the next whole message on stdin, reading only while `may_block` or stdin has
  // bytes now (a reply that is due is never held up by a quiet stdin). False when there is
  // none yet.
  auto next_request = [&](bool may_block) -> bool {
    for (;;) {
      while (auto event = in.next()) {
        if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
          header = std::move(h->text);
          in.expect_blobs(
              declared_blob_lengths(nlohmann::json::parse(header, nullptr, false, true)));
        } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
          std::string message = std::move(header);
          message.push_back('\n');
          for (const std::string& blob : m->blobs) message += blob;
          service.submit(std::move(message));
          ++requests;
          return true;
        } else {
          input_error = std::get<FrameReader::Failure>(*event).message;
          input_done = true;
          return false;
        }
      }
      if (input_done || in.done()) {
        input_done = true;
        return false;
      }
      if (!may_block) {
        pollfd p{0, POLLIN, 0};
        if (::poll(&p, 1, 0) <= 0) return false;
      }
      const ssize_t n = ::read(0, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        if (n < 0) input_error = std::string("cannot read stdin: ") + std::strerror(errno);
        in.finish();
      } else {
        in.feed({chunk, static_cast<std::size_t>(n)});
      }
    }
  };

  for (;;) {
    while (!input_done && service.unanswered() < static_cast<std::size_t>(window) &&
           next_request(service.unanswered() == 0)) {
    }
    if (service.unanswered() == 0) {
      if (input_done) break;
      continue;
    }
    auto reply = service.next_reply();
    if (!reply) {
      std::fprintf(stderr, "shadepipe client: %s; %zu of %zu requests read got no reply\n",
                   reply.error().message.c_str(), requests - replies, requests);
      return kExitIo;
    }
    ++replies;
    const std::string line = reply->header.dump() + "\n";
    std::fwrite(line.data(), 1, line.size(), stdout);
    for (const std::string& blob : reply->blobs) std::fwrite(blob.data(), 1, blob.size(), stdout);
    if (service.unanswered() == 0 && std::fflush(stdout) != 0) {
      std::fprintf(stderr, "shadepipe client: cannot write stdout: %s\n", std::strerror(errno));
      return kExitIo;
    }
  }
  if (std::fflush(stdout) != 0) {
    std::fprintf(stderr, "shadepipe client: cannot write stdout: %s\n", std::strerror(errno));
    return kExitIo;
  }
  if (!quiet && service.reconnects() > 0)
    std::fprintf(
        stderr, "shadepipe client: %zu requests answered; the connection was made again %d times\n",
        replies, service.reconnects());
  if (!input_error.empty()) {
    std::fprintf(stderr, "shadepipe client: stdin: %s\n", input_error.c_str());
    return kExitIo;
  }
  return kExitOk;
}

}  // namespace shadepipe::server
