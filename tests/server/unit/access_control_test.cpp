// Access control of `shadepipe serve` without a process: the token file and its
// comparison (service/access_token.hpp), and ClientStreams enforcing the token, the auth
// message and --idle-timeout-s on socketpairs the test owns, as client_streams_test.cpp
// drives them.
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "service/access_token.hpp"
#include "service/client_streams.hpp"

namespace shadepipe::server {
namespace {

using nlohmann::json;

TEST(AccessToken, EqualOnlyWhenEveryByteAndTheLengthAgree) {
  EXPECT_TRUE(tokens_equal("s3cret", "s3cret"));
  EXPECT_FALSE(tokens_equal("s3cret", "s3creT"));
  EXPECT_FALSE(tokens_equal("s3cret", "s3cre"));
  EXPECT_FALSE(tokens_equal("s3cret", "s3crets3cret"));  // the token repeated is no token
  EXPECT_FALSE(tokens_equal("s3cret", ""));
  EXPECT_FALSE(tokens_equal("", ""));
}

class TokenFile : public ::testing::Test {
 protected:
  std::string write(const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  void TearDown() override { std::filesystem::remove(path); }
  std::string path =
      (std::filesystem::temp_directory_path() / ("shadepipe-token-" + std::to_string(::getpid())))
          .string();
};

TEST_F(TokenFile, OneTrailingNewlineIsStripped) {
  EXPECT_EQ(read_token_file(write("abc\n")).value(), "abc");
  EXPECT_EQ(read_token_file(write("abc\r\n")).value(), "abc");
  EXPECT_EQ(read_token_file(write("abc")).value(), "abc");
  EXPECT_EQ(read_token_file(write("a b\n\n")).value(), "a b\n");
}

TEST_F(TokenFile, EmptyAndMissingFilesAreErrorsNamingThem) {
  const auto empty = read_token_file(write("\n"));
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(empty.error().message,
            "--auth-token-file " + path + " holds no token (the file is empty)");
  const auto missing = read_token_file(path + ".absent");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::io_error);
  EXPECT_EQ(missing.error().message,
            "--auth-token-file " + path + ".absent cannot be read: No such file or directory");
}

TEST(AuthMessage, OnlyOpTokenAndIdAreAllowed) {
  EXPECT_TRUE(is_auth_message(json::parse(R"({"op":"auth"})")));
  EXPECT_FALSE(is_auth_message(json::parse(R"({"op":"render"})")));
  EXPECT_FALSE(auth_message_problem(json::parse(R"({"op":"auth","token":"t","id":1})")));
  EXPECT_FALSE(auth_message_problem(json::parse(R"({"op":"auth","token":"t","blobs":[]})")));
  const auto extra = auth_message_problem(json::parse(R"({"op":"auth","token":"t","a/b":1})"));
  ASSERT_TRUE(extra);
  EXPECT_EQ(extra->path, "/a~1b");
  const auto number = auth_message_problem(json::parse(R"({"op":"auth","token":5})"));
  ASSERT_TRUE(number);
  EXPECT_EQ(number->path, "/token");
  EXPECT_EQ(number->message, "an auth message needs \"token\", a string");
  EXPECT_TRUE(auth_message_problem(json::parse(R"({"op":"auth","token":"t","blobs":[3]})")));
}

struct Recorder final : ClientStreams::Events {
  std::vector<Job> jobs;
  void job(Job j) override { jobs.push_back(std::move(j)); }
  void info(std::uint64_t, std::uint64_t, const json&) override {}
  void dropped(std::uint64_t) override {}
  void input_ended(const ClientStream&) override {}
};

ServeOptions options_with_token(std::string token) {
  ServeOptions options;
  options.quiet = true;
  options.auth_token = std::move(token);
  return options;
}

class AuthStreams : public ::testing::Test {
 protected:
  std::uint64_t connect(UniqueFd& client) {
    int sv[2];
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv), 0);
    EXPECT_TRUE(set_nonblocking(sv[0]));
    EXPECT_TRUE(set_nonblocking(sv[1]));
    client.reset(sv[1]);
    return streams.open_socket("test", UniqueFd(sv[0]));
  }
  static void send(const UniqueFd& client, const std::string& bytes) {
    ASSERT_EQ(::write(client.get(), bytes.data(), bytes.size()),
              static_cast<ssize_t>(bytes.size()));
  }
  /// Everything the client can read now; `closed` says whether the stream then ended.
  static std::string received(const UniqueFd& client, bool* closed = nullptr) {
    std::string out;
    char buf[1 << 16];
    for (;;) {
      const ssize_t n = ::read(client.get(), buf, sizeof(buf));
      if (closed) *closed = n == 0;
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }
  void readable(std::uint64_t id) {
    streams.on_ready(id, POLLIN, false);
    streams.pump_all();
  }
  void erase_finished() {
    streams.erase_finished([](const ClientStream&) {});
  }

  ServeOptions options = options_with_token("s3cret");
  Recorder events;
  ClientStreams streams{options, events};
};

TEST_F(AuthStreams, RightTokenFirstThenRequestsAreServed) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"op\":\"auth\",\"token\":\"s3cret\",\"id\":\"a\"}\n{\"id\":\"r\"}\n");
  readable(id);
  EXPECT_EQ(received(client), "{\"id\":\"a\",\"ok\":true,\"auth\":\"ok\",\"blobs\":[]}\n");
  ASSERT_EQ(events.jobs.size(), 1u);
  EXPECT_EQ(events.jobs[0].id, json("r"));
  EXPECT_EQ(events.jobs[0].seq, 1u);
}

TEST_F(AuthStreams, WrongTokenIsUnauthorizedAndTheConnectionClosed) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"op\":\"auth\",\"token\":\"guess\"}\n{\"id\":\"r\"}\n");
  readable(id);
  EXPECT_TRUE(events.jobs.empty());
  EXPECT_TRUE(streams.find(id)->finished());
  erase_finished();
  bool closed = false;
  EXPECT_EQ(received(client, &closed),
            "{\"id\":null,\"ok\":false,\"error\":{\"code\":\"unauthorized\",\"message\":\"the "
            "token is not the service's (--auth-token-file); the connection is closed\"}}\n");
  EXPECT_TRUE(closed);
}

TEST_F(AuthStreams, ARequestBeforeAuthIsRefusedWithoutReadingItsBlobs) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"id\":\"r\",\"blobs\":[4]}\nabcd");
  readable(id);
  EXPECT_TRUE(events.jobs.empty());
  erase_finished();
  bool closed = false;
  const json reply = json::parse(received(client, &closed));
  EXPECT_TRUE(closed);
  EXPECT_EQ(reply["id"], "r");
  EXPECT_EQ(reply["error"]["code"], "unauthorized");
  EXPECT_EQ(reply["error"]["message"],
            "this service needs a token: the first message of a connection must be {\"op\": "
            "\"auth\", \"token\": \"...\"}; the connection is closed");
}

TEST_F(AuthStreams, AnUnreadableFirstMessageIsUnauthorizedToo) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "not json\n");
  readable(id);
  const json reply = json::parse(received(client));
  EXPECT_EQ(reply["error"]["code"], "unauthorized");
  EXPECT_TRUE(streams.find(id)->finished());
}

TEST_F(AuthStreams, StdioNeedsNoToken) {
  int in[2], out[2];
  ASSERT_EQ(::pipe(in), 0);
  ASSERT_EQ(::pipe(out), 0);
  UniqueFd in_read(in[0]), in_write(in[1]), out_read(out[0]), out_write(out[1]);
  ASSERT_TRUE(set_nonblocking(out_read.get()));
  const std::uint64_t id = streams.open_stdio(in_read.get(), out_write.get());
  send(in_write, "{\"op\":\"auth\",\"token\":\"anything\",\"id\":1}\n{\"id\":\"r\"}\n");
  readable(id);
  EXPECT_EQ(received(out_read), "{\"id\":1,\"ok\":true,\"auth\":\"not_required\",\"blobs\":[]}\n");
  ASSERT_EQ(events.jobs.size(), 1u);
}

TEST_F(AuthStreams, IdleConnectionsAreClosedBusyOnesAreNot) {
  UniqueFd quiet, working;
  const std::uint64_t q = connect(quiet);
  const std::uint64_t w = connect(working);
  send(working, "{\"op\":\"auth\",\"token\":\"s3cret\"}\n{\"id\":\"r\"}\n");
  readable(w);
  ASSERT_EQ(events.jobs.size(), 1u);  // in the service: not idle, however long it takes

  const auto deadline = streams.idle_deadline(300);
  ASSERT_TRUE(deadline);  // the quiet one's; the working one cannot time out now
  EXPECT_EQ(streams.idle_deadline(0), std::nullopt);
  streams.close_idle(*deadline - std::chrono::seconds(1), 300);
  EXPECT_FALSE(streams.find(q)->finished());
  streams.close_idle(*deadline + std::chrono::seconds(1), 300);
  EXPECT_TRUE(streams.find(q)->finished());
  EXPECT_FALSE(streams.find(w)->finished());
  erase_finished();
  bool closed = false;
  EXPECT_EQ(received(quiet, &closed), "");
  EXPECT_TRUE(closed);
  EXPECT_EQ(streams.sockets(), 1u);
}

TEST(OpenAuth, WithoutATokenAuthIsNotRequiredAndMalformedAuthIsInvalid) {
  ServeOptions options = options_with_token("");
  Recorder events;
  ClientStreams streams(options, events);
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0, sv), 0);
  UniqueFd client(sv[1]);
  const std::uint64_t id = streams.open_socket("test", UniqueFd(sv[0]));
  const std::string bytes =
      "{\"op\":\"auth\",\"token\":\"t\"}\n{\"op\":\"auth\",\"token\":\"t\",\"x\":1}\n";
  ASSERT_EQ(::write(client.get(), bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  streams.on_ready(id, POLLIN, false);
  streams.pump_all();
  char buf[4096];
  const ssize_t n = ::read(client.get(), buf, sizeof(buf));
  ASSERT_GT(n, 0);
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(n)),
            "{\"id\":null,\"ok\":true,\"auth\":\"not_required\",\"blobs\":[]}\n"
            "{\"id\":null,\"ok\":false,\"error\":{\"code\":\"invalid_request\",\"message\":\"an "
            "auth message has only \\\"op\\\", \\\"token\\\" and \\\"id\\\"; \\\"x\\\" is not one "
            "of them\",\"path\":\"/x\"}}\n");
}

}  // namespace
}  // namespace shadepipe::server
