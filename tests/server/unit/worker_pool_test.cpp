// WorkerPool without workers: what it decides before any process exists (the queue's limit,
// forgetting a gone client's jobs, the back-off between spawns). Starting, timing out and
// reaping workers are the fault and reliability tiers' (tests/reliability).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "service/worker_pool.hpp"

namespace shadepipe::server {
namespace {

/// What the pool handed back.
struct Recorder final : WorkerPool::Events {
  struct Sent {
    std::uint64_t conn, seq;
    std::string header;
  };
  std::vector<Sent> replies;
  int backend_changes = 0;

  void reply(std::uint64_t conn, std::uint64_t seq, Reply r) override {
    replies.push_back({conn, seq, std::move(r.header)});
  }
  bool wants_reply(std::uint64_t) const override { return true; }
  void backend_changed() override { ++backend_changes; }
};

Job job_for(std::uint64_t conn, std::uint64_t seq) {
  Job job;
  job.conn = conn;
  job.seq = seq;
  job.id = "r" + std::to_string(seq);
  job.header = "{}";
  return job;
}

TEST(WorkerPool, PastMaxQueueAJobIsAnsweredOverloaded) {
  ServeOptions options;
  options.quiet = true;
  options.max_queue = 2;
  Recorder events;
  WorkerPool pool(options, WorkerConfig{}, events);
  pool.submit(job_for(0, 0));
  pool.submit(job_for(0, 1));
  EXPECT_TRUE(events.replies.empty());
  pool.submit(job_for(1, 0));
  ASSERT_EQ(events.replies.size(), 1u);
  EXPECT_EQ(events.replies[0].conn, 1u);
  EXPECT_EQ(events.replies[0].seq, 0u);
  EXPECT_EQ(events.replies[0].header,
            "{\"id\":\"r0\",\"ok\":false,\"error\":{\"code\":\"overloaded\",\"message\":\"the "
            "service is overloaded: 2 requests are already waiting for a render worker (the "
            "server's --max-queue); try again later\"}}\n");
  EXPECT_EQ(pool.queued(), 2u);
  EXPECT_EQ(pool.in_flight(), 2u);
  EXPECT_EQ(events.backend_changes, 0);
}

TEST(WorkerPool, DropForgetsTheQueuedJobsOfOneStream) {
  ServeOptions options;
  options.quiet = true;
  Recorder events;
  WorkerPool pool(options, WorkerConfig{}, events);
  pool.submit(job_for(0, 0));
  pool.submit(job_for(1, 0));
  pool.submit(job_for(0, 1));
  pool.drop(0);
  EXPECT_EQ(pool.queued(), 1u);
  EXPECT_TRUE(events.replies.empty());
  EXPECT_EQ(pool.describe_workers(), ReplyJson::array());
  EXPECT_TRUE(pool.gl_info().is_null());
  EXPECT_FALSE(pool.backend_error());
}

TEST(WorkerPool, BackoffWaitsFromTheSecondCrashDoublingUpTo5s) {
  EXPECT_EQ(WorkerPool::backoff_ms(0), 0);
  EXPECT_EQ(WorkerPool::backoff_ms(1), 0);
  EXPECT_EQ(WorkerPool::backoff_ms(2), 100);
  EXPECT_EQ(WorkerPool::backoff_ms(3), 200);
  EXPECT_EQ(WorkerPool::backoff_ms(7), 3200);
  EXPECT_EQ(WorkerPool::backoff_ms(8), 5000);
  EXPECT_EQ(WorkerPool::backoff_ms(1000), 5000);
}

}  // namespace
}  // namespace shadepipe::server
