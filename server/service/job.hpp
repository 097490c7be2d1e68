// A job: one validated render request on its way from a client stream (client_streams.hpp)
// through the worker pool (worker_pool.hpp) and back as a reply. It is the whole interface
// between the two: the streams make Jobs, the pool runs them, and a reply finds its way home
// by the job's (conn, seq).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "protocol/request.hpp"

namespace shadepipe::server {

using Clock = std::chrono::steady_clock;

/// Milliseconds from `from` to `to`, for the timings a reply reports.
inline double ms_between(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

/// A validated render request waiting for, or held by, a worker.
struct Job {
  std::uint64_t conn = 0;  ///< the client stream it came on
  std::uint64_t seq = 0;   ///< its place among that stream's requests (replies go in this order)
  nlohmann::json id;       ///< the request's id, for its reply
  std::string header;      ///< the header line as the client sent it, without "\n"
  std::vector<std::string> blobs;
  OutputOptions::Encoding encoding = OutputOptions::Encoding::binary;
  Clock::time_point received, dispatched;
  double parse_ms = 0;  ///< the supervisor's validation time
};

}  // namespace shadepipe::server
