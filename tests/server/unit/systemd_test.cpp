// systemd's conventions without systemd (service/systemd.hpp): the LISTEN_* variables as
// sd_listen_fds(3) reads them, notifications received on a socket the test binds, and
// Listener::adopt on sockets the test made as systemd would.
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstring>
#include <filesystem>
#include <string>

#include "service/listener.hpp"
#include "service/systemd.hpp"

namespace shadepipe::server {
namespace {

TEST(PassedSockets, DescriptorsFromThreeWithTheirNames) {
  const auto sockets = passed_sockets("42", "2", "web:admin", 42);
  ASSERT_TRUE(sockets);
  ASSERT_EQ(sockets->size(), 2u);
  EXPECT_EQ((*sockets)[0].fd, 3);
  EXPECT_EQ((*sockets)[0].name, "web");
  EXPECT_EQ((*sockets)[1].fd, 4);
  EXPECT_EQ((*sockets)[1].name, "admin");
}

TEST(PassedSockets, UnnamedAreUnknownAndAnotherProcesssAreNotOurs) {
  const auto unnamed = passed_sockets("42", "1", nullptr, 42);
  ASSERT_TRUE(unnamed);
  EXPECT_EQ((*unnamed)[0].name, "unknown");
  EXPECT_TRUE(passed_sockets("41", "1", nullptr, 42)->empty());
  EXPECT_TRUE(passed_sockets(nullptr, "1", nullptr, 42)->empty());
  EXPECT_TRUE(passed_sockets(nullptr, nullptr, nullptr, 42)->empty());
}

TEST(PassedSockets, MalformedVariablesAreErrors) {
  EXPECT_EQ(passed_sockets("x", "1", nullptr, 42).error().message,
            "LISTEN_PID is \"x\", not a process id");
  EXPECT_EQ(passed_sockets("42", "-1", nullptr, 42).error().message,
            "LISTEN_FDS is \"-1\", not a descriptor count");
  EXPECT_EQ(passed_sockets("42", "2", "one", 42).error().message,
            "LISTEN_FDNAMES names 1 descriptors where LISTEN_FDS says 2");
}

/// A datagram socket bound at `address` (a path, or "@name" for an abstract one), as
/// systemd's notify socket is.
UniqueFd notify_socket(const std::string& address) {
  UniqueFd fd(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, address.data(), address.size());
  socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address.size());
  if (address[0] == '@') addr.sun_path[0] = '\0';
  EXPECT_EQ(::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), length), 0)
      << std::strerror(errno);
  return fd;
}

std::string next_datagram(const UniqueFd& fd) {
  char buf[256];
  const ssize_t n = ::recv(fd.get(), buf, sizeof(buf), MSG_DONTWAIT);
  return n < 0 ? std::string("(none)") : std::string(buf, static_cast<std::size_t>(n));
}

TEST(SystemdNotifier, SendsEachStateAsOneDatagram) {
  const std::string abstract = "@shadepipe-notify-test-" + std::to_string(::getpid());
  const UniqueFd a = notify_socket(abstract);
  const SystemdNotifier to_abstract(abstract);
  EXPECT_EQ(to_abstract.notify("READY=1"), std::nullopt);
  EXPECT_EQ(to_abstract.notify("STOPPING=1"), std::nullopt);
  EXPECT_EQ(next_datagram(a), "READY=1");
  EXPECT_EQ(next_datagram(a), "STOPPING=1");

  const std::string path =
      (std::filesystem::temp_directory_path() / ("shadepipe-notify-" + std::to_string(::getpid())))
          .string();
  std::filesystem::remove(path);
  const UniqueFd p = notify_socket(path);
  EXPECT_EQ(SystemdNotifier(path).notify("READY=1"), std::nullopt);
  EXPECT_EQ(next_datagram(p), "READY=1");
  std::filesystem::remove(path);
}

TEST(SystemdNotifier, OffWithoutAnAddressAndAnErrorForABadOne) {
  EXPECT_FALSE(SystemdNotifier(std::string()).enabled());
  EXPECT_EQ(SystemdNotifier(std::string()).notify("READY=1"), std::nullopt);
  EXPECT_EQ(SystemdNotifier("relative").notify("READY=1"),
            "NOTIFY_SOCKET \"relative\" is not a socket path or an @abstract address");
  EXPECT_TRUE(SystemdNotifier("@shadepipe-nobody-listens-here").notify("READY=1"));
}

/// A TCP socket listening on `address` (network order) and a free port, as systemd passes.
UniqueFd tcp_listener(std::uint32_t address) {
  UniqueFd fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = address;
  EXPECT_EQ(::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)), 0);
  EXPECT_EQ(::listen(fd.get(), 4), 0);
  return fd;
}

TEST(ListenerAdopt, TakesAListeningTcpSocketAndSaysWhereItIs) {
  const auto loopback = Listener::adopt(tcp_listener(htonl(INADDR_LOOPBACK)), "web");
  ASSERT_TRUE(loopback) << loopback.error().message;
  EXPECT_TRUE(loopback.value()->describe().starts_with("tcp:127.0.0.1:"));
  EXPECT_FALSE(loopback.value()->reachable_from_network());
  const auto any = Listener::adopt(tcp_listener(htonl(INADDR_ANY)), "web");
  ASSERT_TRUE(any);
  EXPECT_TRUE(any.value()->reachable_from_network());
}

TEST(ListenerAdopt, RefusesWhatIsNotAListeningStreamSocket) {
  UniqueFd unbound(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  const int fd = unbound.get();
  const auto r = Listener::adopt(std::move(unbound), "web");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "the descriptor " + std::to_string(fd) +
                                   " systemd passed as \"web\" is not a listening stream socket "
                                   "(ListenStream= in the .socket unit)");
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  ::close(pipe_fds[1]);
  EXPECT_FALSE(Listener::adopt(UniqueFd(pipe_fds[0]), "p"));
}

TEST(ListenerOpen, UnixSocketFileGetsItsMode) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("shadepipe-mode-" + std::to_string(::getpid()) + ".sock"))
                               .string();
  {
    const auto listener = Listener::open("unix:" + path, 0600);
    ASSERT_TRUE(listener) << listener.error().message;
    struct stat st {};
    ASSERT_EQ(::stat(path.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u);
    EXPECT_FALSE(listener.value()->reachable_from_network());
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  {
    const auto listener = Listener::open("unix:" + path);
    ASSERT_TRUE(listener);
    struct stat st {};
    ASSERT_EQ(::stat(path.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0660u);
  }
}

}  // namespace
}  // namespace shadepipe::server
