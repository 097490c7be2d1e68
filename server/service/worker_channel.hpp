// The worker's end of its channel to the supervisor (the messages are listed in
// worker.hpp). Two threads of the worker write to it: the GL thread ("hello", "started",
// "ready", and the results it makes itself) and the encode stage (encode_stage.hpp: the
// results of the renders it encodes). Each message goes out whole under one lock, so two
// never interleave; which comes first is the callers' business.
#pragma once

#include <mutex>
#include <vector>

#include <shadepipe/error.hpp>

#include "protocol/reply.hpp"

namespace shadepipe::server {

/// One socket to the supervisor, shared by the worker's threads.
class WorkerChannel {
 public:
  /// Writes to `fd`, which stays the caller's.
  explicit WorkerChannel(int fd) : fd_(fd) {}
  WorkerChannel(const WorkerChannel&) = delete;
  WorkerChannel& operator=(const WorkerChannel&) = delete;

  /// Writes a header line and then each image's bytes (its blobs); false when the channel
  /// broke.
  bool send(const ReplyJson& header, const std::vector<ReplyImage>& images = {});
  /// {"kind": "result", "ok": true, "fields", "stats", "images", "blobs", "types"} and the
  /// images.
  bool send_result(ReplyBody body, ReplyJson stats);
  /// {"kind": "result", "ok": false, "error": ...}.
  bool send_error(const Error& error);

 private:
  int fd_;
  std::mutex mutex_;
};

}  // namespace shadepipe::server
