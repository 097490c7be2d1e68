// ClientStreams: the supervisor's client side without GL, workers or a poll loop. Each test
// opens streams on socketpairs it owns, writes a client's bytes into the far end, tells the
// streams that their descriptor is ready (as poll() would), and reads back what the client
// would receive. Jobs and replies stand in for the worker pool.
#include <gtest/gtest.h>

#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "gltf_builder.hpp"
#include "protocol/reply.hpp"
#include "service/client_streams.hpp"

namespace shadepipe::server {
namespace {

using nlohmann::json;

/// What the streams handed on, in order.
struct Recorder final : ClientStreams::Events {
  std::vector<Job> jobs;
  struct Info {
    std::uint64_t conn, seq;
    json id;
  };
  std::vector<Info> infos;
  std::vector<std::uint64_t> dropped_streams;
  std::vector<std::uint64_t> ended_streams;

  void job(Job j) override { jobs.push_back(std::move(j)); }
  void info(std::uint64_t conn, std::uint64_t seq, const json& id) override {
    infos.push_back({conn, seq, id});
  }
  void dropped(std::uint64_t conn) override { dropped_streams.push_back(conn); }
  void input_ended(const ClientStream& stream) override { ended_streams.push_back(stream.id); }
};

/// SIGPIPE ignored for the test's life, as the supervisor ignores it: a write to a peer that
/// closed its end fails with EPIPE instead of ending the process.
class IgnoreSigpipe {
 public:
  IgnoreSigpipe() {
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    ::sigaction(SIGPIPE, &ignore, &old_);
  }
  ~IgnoreSigpipe() { ::sigaction(SIGPIPE, &old_, nullptr); }
  IgnoreSigpipe(const IgnoreSigpipe&) = delete;
  IgnoreSigpipe& operator=(const IgnoreSigpipe&) = delete;

 private:
  struct sigaction old_ {};
};

/// A reply whose header says which request it answers, with optional blobs.
Reply reply_for(const std::string& name, std::vector<std::string> blobs = {}) {
  return Reply{"{\"id\":\"" + name + "\"}\n", std::move(blobs)};
}

/// A one-triangle glTF binary: the smallest asset a request can carry as a blob.
std::string triangle_glb() {
  shadepipe::testing::GltfBuilder b;
  const int position = b.add_vec3({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.add_node({{"mesh", b.add_mesh(position)}});
  b.add_scene({0});
  const std::vector<std::uint8_t> bytes = b.glb();
  return std::string(bytes.begin(), bytes.end());
}

ServeOptions quiet_options() {
  ServeOptions options;
  options.quiet = true;  // mark_broken's log line would only clutter the test's output
  return options;
}

class ClientStreamsTest : public ::testing::Test {
 protected:
  /// A new stream on a socketpair; `client` gets the client's end (non-blocking).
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

  /// Everything the client can read now.
  static std::string received(const UniqueFd& client) {
    std::string out;
    char buf[1 << 16];
    for (;;) {
      const ssize_t n = ::read(client.get(), buf, sizeof(buf));
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }

  /// What the loop does when the stream's descriptor is readable.
  void readable(std::uint64_t id) {
    streams.on_ready(id, POLLIN, false);
    streams.pump_all();
  }

  /// The events each_poll_fd asks for on stream `id` (0: not polled).
  short polled_events(std::uint64_t id) const {
    short wanted = 0;
    streams.each_poll_fd([&](int, short e, std::uint64_t stream, bool) {
      if (stream == id) wanted = static_cast<short>(wanted | e);
    });
    return wanted;
  }

  ServeOptions options = quiet_options();
  Recorder events;
  ClientStreams streams{options, events};
};

TEST_F(ClientStreamsTest, FramedRequestBecomesAJobWithItsBlobs) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  const std::string glb = triangle_glb();
  const std::string header =
      R"({"id":"tri","objects":[{"name":"t","mesh":{"gltf":{"blob":0}}}],"blobs":[)" +
      std::to_string(glb.size()) + "]}";
  // The header first, its blob in two pieces later: the job waits for the last byte.
  send(client, header + "\n" + glb.substr(0, 10));
  readable(id);
  EXPECT_TRUE(events.jobs.empty());
  send(client, glb.substr(10));
  readable(id);

  ASSERT_EQ(events.jobs.size(), 1u);
  const Job& job = events.jobs[0];
  EXPECT_EQ(job.conn, id);
  EXPECT_EQ(job.seq, 0u);
  EXPECT_EQ(job.id, json("tri"));
  EXPECT_EQ(job.header, header);
  ASSERT_EQ(job.blobs.size(), 1u);
  EXPECT_EQ(job.blobs[0], glb);
  EXPECT_EQ(job.encoding, OutputOptions::Encoding::binary);
  EXPECT_TRUE(events.infos.empty());
  EXPECT_EQ(received(client), "");  // nothing is answered until the job's reply comes

  streams.deliver(id, 0, reply_for("tri", {"PNG"}));
  EXPECT_EQ(received(client), "{\"id\":\"tri\"}\nPNG");
}

TEST_F(ClientStreamsTest, InfoRequestGoesToTheInfoEventInItsPlace) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"id\":1,\"objects\":[]}\n{\"op\":\"info\",\"id\":\"i\"}\n");
  readable(id);
  ASSERT_EQ(events.infos.size(), 1u);
  EXPECT_EQ(events.infos[0].conn, id);
  EXPECT_EQ(events.infos[0].seq, 1u);
  EXPECT_EQ(events.infos[0].id, json("i"));
}

TEST_F(ClientStreamsTest, RepliesDeliveredOutOfOrderAreWrittenInRequestOrder) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"id\":\"a\"}\n{\"id\":\"b\"}\n{\"id\":\"c\"}\n");
  readable(id);
  ASSERT_EQ(events.jobs.size(), 3u);
  for (std::uint64_t i = 0; i < 3; ++i) EXPECT_EQ(events.jobs[i].seq, i);

  streams.deliver(id, 2, reply_for("c", {"cc"}));
  streams.deliver(id, 1, reply_for("b"));
  EXPECT_EQ(received(client), "");  // b and c wait for a
  streams.deliver(id, 0, reply_for("a", {"aa", "AA"}));
  EXPECT_EQ(received(client), "{\"id\":\"a\"}\naaAA{\"id\":\"b\"}\n{\"id\":\"c\"}\ncc");
}

TEST_F(ClientStreamsTest, MalformedHeaderGetsItsErrorInOrderAndTheStreamGoesOn) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"id\":\"a\"}\n[1]\n{\"id\":\"c\"}\n");
  readable(id);
  // The array is answered here; the requests around it became jobs 0 and 2.
  ASSERT_EQ(events.jobs.size(), 2u);
  EXPECT_EQ(events.jobs[0].seq, 0u);
  EXPECT_EQ(events.jobs[1].seq, 2u);
  EXPECT_EQ(events.jobs[1].id, json("c"));
  EXPECT_EQ(received(client), "");  // the error waits for the reply before it

  streams.deliver(id, 0, reply_for("a"));
  EXPECT_EQ(received(client),
            "{\"id\":\"a\"}\n"
            "{\"id\":null,\"ok\":false,\"error\":{\"code\":\"invalid_json\",\"message\":\"a "
            "request header must be a JSON object, got array\"}}\n");
  streams.deliver(id, 2, reply_for("c"));
  EXPECT_EQ(received(client), "{\"id\":\"c\"}\n");
}

TEST_F(ClientStreamsTest, InvalidRequestIsAnsweredWithItsIdAndPath) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"id\":5,\"width\":\"wide\"}\n");
  readable(id);
  EXPECT_TRUE(events.jobs.empty());
  const json reply = json::parse(received(client));
  EXPECT_EQ(reply["id"], 5);
  EXPECT_EQ(reply["ok"], false);
  EXPECT_EQ(reply["error"]["code"], "invalid_request");
  EXPECT_EQ(reply["error"]["path"], "/width");
}

TEST_F(ClientStreamsTest, PeerThatStopsReadingDoesNotBlockOtherStreams) {
  UniqueFd slow_client, fast_client;
  const std::uint64_t slow = connect(slow_client);
  const std::uint64_t fast = connect(fast_client);

  send(slow_client, "{\"id\":\"big\"}\n");
  readable(slow);
  ASSERT_EQ(events.jobs.size(), 1u);
  // A reply larger than the buffer limit, to a client that reads nothing: it stays queued,
  // and the stream's next request is not taken (nor its descriptor polled for input).
  const std::string image(kMaxBufferedReplies + (std::size_t{1} << 20), 'x');
  streams.deliver(slow, 0, reply_for("big", {image}));
  ASSERT_GE(streams.find(slow)->out.bytes(), kMaxBufferedReplies);
  send(slow_client, "{\"id\":\"next\"}\n");
  readable(slow);
  EXPECT_EQ(events.jobs.size(), 1u);
  EXPECT_EQ(polled_events(slow), POLLOUT);

  send(fast_client, "{\"id\":\"f\"}\n");
  readable(fast);
  ASSERT_EQ(events.jobs.size(), 2u);
  EXPECT_EQ(events.jobs[1].conn, fast);
  streams.deliver(fast, 0, reply_for("f"));
  EXPECT_EQ(received(fast_client), "{\"id\":\"f\"}\n");
  EXPECT_EQ(polled_events(fast), POLLIN);

  // Once the slow client reads its reply, its next request is taken.
  std::string got;
  const std::size_t expected = std::string("{\"id\":\"big\"}\n").size() + image.size();
  while (got.size() < expected) {
    const std::string piece = received(slow_client);
    ASSERT_FALSE(piece.empty());
    got += piece;
    streams.on_ready(slow, POLLOUT, false);
  }
  EXPECT_EQ(got, "{\"id\":\"big\"}\n" + image);
  streams.pump_all();
  ASSERT_EQ(events.jobs.size(), 3u);
  EXPECT_EQ(events.jobs[2].id, json("next"));
  EXPECT_EQ(events.jobs[2].seq, 1u);
}

TEST_F(ClientStreamsTest, PeerThatIsGoneIsDroppedAndOthersGoOn) {
  IgnoreSigpipe sigpipe;
  UniqueFd gone_client, other_client;
  const std::uint64_t gone = connect(gone_client);
  const std::uint64_t other = connect(other_client);
  send(gone_client, "{\"id\":1}\n{\"id\":2}\n");
  readable(gone);
  send(other_client, "{\"id\":3}\n");
  readable(other);
  ASSERT_EQ(events.jobs.size(), 3u);

  gone_client.reset();
  streams.deliver(gone, 0, reply_for("1"));  // the write fails: the stream is broken
  EXPECT_EQ(events.dropped_streams, std::vector<std::uint64_t>{gone});
  EXPECT_FALSE(streams.wants_reply(gone));
  EXPECT_TRUE(streams.wants_reply(other));
  streams.deliver(gone, 1, reply_for("2"));  // dropped
  EXPECT_EQ(polled_events(gone), 0);

  std::vector<std::uint64_t> closed;
  streams.erase_finished([&](const ClientStream& c) { closed.push_back(c.id); });
  EXPECT_EQ(closed, std::vector<std::uint64_t>{gone});
  EXPECT_EQ(streams.find(gone), nullptr);

  streams.deliver(other, 0, reply_for("3"));
  EXPECT_EQ(received(other_client), "{\"id\":\"3\"}\n");
}

TEST_F(ClientStreamsTest, EndOfInputAfterPendingRequestsStillAnswersThem) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"id\":\"a\"}\n{\"id\":\"b\"}\n");
  ASSERT_EQ(::shutdown(client.get(), SHUT_WR), 0);
  readable(id);  // the bytes (a short read ends the turn)
  readable(id);  // the end of the stream, which poll() reports next
  ASSERT_EQ(events.jobs.size(), 2u);
  EXPECT_EQ(events.ended_streams, std::vector<std::uint64_t>{id});
  EXPECT_EQ(polled_events(id), 0);  // nothing more to read, nothing to write yet

  std::vector<std::uint64_t> closed;
  auto collect = [&](const ClientStream& c) { closed.push_back(c.id); };
  streams.erase_finished(collect);
  EXPECT_TRUE(closed.empty());  // replies are owed

  streams.deliver(id, 1, reply_for("b"));
  streams.erase_finished(collect);
  EXPECT_TRUE(closed.empty());
  streams.deliver(id, 0, reply_for("a"));
  EXPECT_EQ(received(client), "{\"id\":\"a\"}\n{\"id\":\"b\"}\n");
  streams.erase_finished(collect);
  EXPECT_EQ(closed, std::vector<std::uint64_t>{id});
  EXPECT_TRUE(streams.empty());
}

TEST_F(ClientStreamsTest, EndOfInputInsideAMessageAnswersItTruncated) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"id\":\"a\"}\n{\"id\":\"cut\",\"blobs\":[10]}\nabc");
  ASSERT_EQ(::shutdown(client.get(), SHUT_WR), 0);
  readable(id);  // the bytes (a short read ends the turn)
  readable(id);  // the end of the stream, which poll() reports next
  ASSERT_EQ(events.jobs.size(), 1u);
  streams.deliver(id, 0, reply_for("a"));
  EXPECT_EQ(received(client),
            "{\"id\":\"a\"}\n"
            "{\"id\":\"cut\",\"ok\":false,\"error\":{\"code\":\"truncated\",\"message\":\"the "
            "stream ended after 3 of the 10 blob bytes the header declared\"}}\n");
  streams.erase_finished([](const ClientStream&) {});
  EXPECT_TRUE(streams.empty());
}

TEST_F(ClientStreamsTest, StoppingReadsNoMoreButAnswersWhatWasRead) {
  UniqueFd client;
  const std::uint64_t id = connect(client);
  send(client, "{\"id\":\"a\"}\n{\"id\":");
  readable(id);
  streams.stop_reading();
  send(client, "\"late\"}\n");
  readable(id);
  ASSERT_EQ(events.jobs.size(), 1u);
  EXPECT_EQ(polled_events(id), 0);
  EXPECT_TRUE(events.ended_streams.empty());  // stopped, not ended by the client
  streams.deliver(id, 0, reply_for("a"));
  EXPECT_EQ(received(client),
            "{\"id\":\"a\"}\n"
            "{\"id\":null,\"ok\":false,\"error\":{\"code\":\"truncated\",\"message\":\"the "
            "service is shutting down and stopped reading mid-message: the stream ended inside a "
            "header line (6 bytes without a terminating \\\"\\\\n\\\")\"}}\n");
  streams.erase_finished([](const ClientStream&) {});
  EXPECT_TRUE(streams.empty());
}

}  // namespace
}  // namespace shadepipe::server
