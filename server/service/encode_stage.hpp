// The encode stage of a render worker (issue 17, item 4): a thread that encodes one drawn
// render's PNG and sends its result message while the worker's GL thread draws the next
// request. A client that pipelines then gets an image every max(draw, encode) rather than
// every draw + encode. The GL context never leaves the GL thread: the stage sees only the
// 8-bit image, swapped out of the service's output without a copy, and hands its storage
// back for a later draw to read back into.
//
// One render at a time: the GL thread waits until the stage is idle before it hands over
// the next render, and before it sends a result of its own (an error, a compare, a float
// format), so results leave in request order. The PNG bytes are those RenderService::render
// writes: the same encoder options, the same input.
#pragma once

#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include <shadepipe/image.hpp>
#include <shadepipe/png.hpp>

#include "protocol/render_result.hpp"
#include "service/worker_channel.hpp"

namespace shadepipe::server {

/// A render drawn by the GL thread, waiting for its PNG.
struct DrawnRender {
  RenderResult result;  ///< everything but png and encode_ms (RenderService::draw_only)
  Image image;          ///< the drawn image (RenderService::take_image)
  PngOptions options;   ///< RenderService::png_options_for
  double parse_ms = 0;  ///< the worker's parse time, for the stats
};

/// The worker's second thread: encodes a DrawnRender and sends its result on the channel.
class EncodeStage {
 public:
  /// Starts the thread. Results go out on `channel` (which must outlive the stage), their
  /// stats naming `worker_pid`.
  EncodeStage(WorkerChannel& channel, long worker_pid);
  /// Finishes the render in hand (its result is sent), then joins the thread.
  ~EncodeStage();
  EncodeStage(const EncodeStage&) = delete;
  EncodeStage& operator=(const EncodeStage&) = delete;

  /// Blocks until the stage holds no render. Swaps the storage of the last image it encoded
  /// into `spare` (empty before the first). False once a send of the stage has failed: the
  /// channel is broken.
  bool wait_idle(Image& spare);
  /// Hands over a drawn render: the stage encodes it and sends its result (or its encode
  /// error). Call only when idle (after wait_idle).
  void start(DrawnRender render);

 private:
  void loop();
  /// Encodes and sends; false when the send failed.
  bool finish(DrawnRender& render);

  WorkerChannel& channel_;
  long worker_pid_;
  PngEncoder encoder_;  ///< used only on the stage's thread
  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::optional<DrawnRender> job_;  ///< handed over, not yet sent
  Image done_;                      ///< the storage of the last image encoded
  bool broken_ = false;
  bool stop_ = false;
  std::thread thread_;  // last: starts once everything above exists
};

}  // namespace shadepipe::server
