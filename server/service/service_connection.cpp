#include "service/service_connection.hpp"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <limits>
#include <thread>
#include <utility>
#include <variant>

namespace shadepipe::server {

namespace {

using nlohmann::json;

/// Replies are our own service's: no bounds beyond memory.
FrameReader unbounded_reader() {
  return FrameReader(FrameLimits{std::numeric_limits<std::size_t>::max(),
                                 std::numeric_limits<std::uint64_t>::max()});
}

Error io_error(std::string message) {
  return make_error(ErrorCode::io_error, std::move(message));
}

/// Whether a reply says the service did not take the request at all, so that sending it
/// again (on a new connection) is the remedy.
bool asks_for_resend(const ReplyJson& header) {
  if (header.value("ok", true)) return false;
  const auto error = header.find("error");
  if (error == header.end() || !error->is_object()) return false;
  const std::string code = error->value("code", std::string());
  return code == "overloaded" || code == "truncated";
}

}  // namespace

Result<UniqueFd> connect_to_service(const std::string& address) {
  if (address.starts_with("unix:")) {
    const std::string path = address.substr(5);
    sockaddr_un sa{};
    sa.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof sa.sun_path)
      return io_error(address + ": not a socket path");
    std::memcpy(sa.sun_path, path.data(), path.size());
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!fd || ::connect(fd.get(), reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0)
      return io_error("cannot connect to " + address + ": " + std::strerror(errno));
    return fd;
  }
  if (!address.starts_with("tcp:") || address.rfind(':') <= 4)
    return io_error("an address is unix:PATH or tcp:HOST:PORT, not \"" + address + "\"");
  std::string host = address.substr(4, address.rfind(':') - 4);
  const std::string port = address.substr(address.rfind(':') + 1);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0)
    return io_error("cannot resolve " + address + ": " + ::gai_strerror(rc));
  int e = 0;
  UniqueFd fd;
  for (addrinfo* a = found; a != nullptr && !fd; a = a->ai_next) {
    fd.reset(::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol));
    if (fd && ::connect(fd.get(), a->ai_addr, a->ai_addrlen) != 0) {
      e = errno;
      fd.reset();
    }
  }
  ::freeaddrinfo(found);
  if (!fd) return io_error("cannot connect to " + address + ": " + std::strerror(e));
  return fd;
}

ResendingConnection::ResendingConnection(ConnectOptions options)
    : options_(std::move(options)), reader_(unbounded_reader()) {
  options_.tries = std::max(1, options_.tries);
}

Status ResendingConnection::open() {
  if (!fd_) {
    if (auto s = reconnect(); !s) return s;
  }
  // With a token, the auth exchange is finished here, so that a wrong token fails now.
  while (awaiting_auth_) {
    if (auto refused = take_reply(); refused && !*refused) return refused->error();
    if (!awaiting_auth_) break;
    if (!fd_) return io_error("lost " + options_.address + " while authenticating: " + last_error_);
    if (auto s = exchange_bytes(); !s) return s;
  }
  return Ok{};
}

void ResendingConnection::submit(std::string message) {
  unanswered_.push_back(std::move(message));
}

void ResendingConnection::lose(std::string why) {
  fd_.reset();
  reader_ = unbounded_reader();
  written_ = offset_ = 0;
  awaiting_auth_ = false;
  last_error_ = std::move(why);
}

Status ResendingConnection::reconnect() {
  while (failures_ < options_.tries) {
    if (failures_ > 0) {
      const int shift = std::min(failures_ - 1, 6);
      std::this_thread::sleep_for(std::chrono::milliseconds(std::min(50 << shift, 2000)));
    }
    ++failures_;
    auto fd = connect_to_service(options_.address);
    if (!fd) {
      last_error_ = fd.error().message;
      continue;
    }
    if (!set_nonblocking(fd->get())) {
      last_error_ = std::string("fcntl: ") + std::strerror(errno);
      continue;
    }
    fd_ = std::move(fd.value());
    if (connected_once_) ++reconnects_;
    connected_once_ = true;
    auth_.clear();
    auth_done_ = 0;
    if (!options_.token.empty()) {
      auth_ = json({{"op", "auth"}, {"id", "auth"}, {"token", options_.token}}).dump() + "\n";
      awaiting_auth_ = true;
    }
    return Ok{};
  }
  return io_error("gave up on " + options_.address + " after " + std::to_string(options_.tries) +
                  (options_.tries == 1 ? " try" : " tries in a row") +
                  " without a reply: " + last_error_);
}

Status ResendingConnection::write_some() {
  auto write = [&](const std::string& bytes, std::size_t& done) -> bool {
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_.get(), bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return false;
      if (n <= 0) {
        lose(std::string("the connection broke while sending: ") + std::strerror(errno));
        return false;
      }
      done += static_cast<std::size_t>(n);
    }
    return true;
  };
  if (!write(auth_, auth_done_)) return Ok{};
  while (fd_ && written_ < unanswered_.size()) {
    if (!write(unanswered_[written_], offset_)) break;
    ++written_;
    offset_ = 0;
  }
  return Ok{};
}

std::optional<Result<ReplyMessage>> ResendingConnection::take_reply() {
  while (auto event = reader_.next()) {
    if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
      header_ = ReplyJson::parse(h->text, nullptr, false);
      if (header_.is_discarded() || !header_.is_object()) {
        lose("the service sent a header that is not a JSON object");
        return std::nullopt;
      }
      reader_.expect_blobs(declared_blob_lengths(header_));
    } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
      if (awaiting_auth_) {
        awaiting_auth_ = false;
        if (!header_.value("ok", false))
          return Result<ReplyMessage>(
              io_error(options_.address + " refused the token: " +
                       header_.value("error", ReplyJson::object())
                           .value("message", std::string("no reason given"))));
        continue;
      }
      if (header_.value("ok", true) == false &&
          header_.value("error", ReplyJson::object()).value("code", std::string()) ==
              "unauthorized") {
        // The service closes the connection and would refuse a resend: this reply is the
        // request's, and every later one fails.
        refused_ = options_.address + " refused the connection: " +
                   header_["error"].value("message", std::string("no reason given"));
        lose(refused_);
        unanswered_.pop_front();
        return Result<ReplyMessage>(ReplyMessage{std::move(header_), std::move(m->blobs)});
      }
      if (asks_for_resend(header_)) {
        lose("the service did not take a request: " +
             header_["error"].value("message", std::string("no reason given")));
        return std::nullopt;
      }
      failures_ = 0;
      unanswered_.pop_front();
      // A reply before its request was written whole (the service answered its header
      // alone) ends that request: the rest of it is not sent.
      if (written_ > 0) {
        --written_;
      } else {
        offset_ = 0;
      }
      return Result<ReplyMessage>(ReplyMessage{std::move(header_), std::move(m->blobs)});
    } else {
      lose("the connection ended inside a reply");
      return std::nullopt;
    }
  }
  if (reader_.done()) lose("the service closed the connection with requests unanswered");
  return std::nullopt;
}

Result<ReplyMessage> ResendingConnection::next_reply() {
  if (unanswered_.empty())
    return make_error(ErrorCode::internal, "next_reply with no request unanswered");
  for (;;) {
    if (!refused_.empty()) return io_error(refused_);
    if (!fd_) {
      if (auto s = reconnect(); !s) return s.error();
    }
    if (auto reply = take_reply()) return std::move(*reply);
    if (!fd_) continue;
    if (auto s = exchange_bytes(); !s) return s.error();
  }
}

Status ResendingConnection::exchange_bytes() {
  char chunk[1 << 16];
  for (;;) {
    if (auto s = write_some(); !s) return s;
    if (!fd_) return Ok{};
    const bool want_out = auth_done_ < auth_.size() || written_ < unanswered_.size();
    pollfd p{fd_.get(), static_cast<short>(POLLIN | (want_out ? POLLOUT : 0)), 0};
    if (::poll(&p, 1, -1) < 0) {
      if (errno == EINTR) continue;
      return io_error(std::string("poll: ") + std::strerror(errno));
    }
    if (!(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;  // only room to write
    const ssize_t n = ::read(fd_.get(), chunk, sizeof chunk);
    if (n > 0) {
      reader_.feed({chunk, static_cast<std::size_t>(n)});
    } else if (n == 0) {
      reader_.finish();
    } else if (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK) {
      lose(std::string("the connection broke: ") + std::strerror(errno));
    }
    return Ok{};
  }
}

}  // namespace shadepipe::server
