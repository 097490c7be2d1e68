#include "service/encode_stage.hpp"

#include <utility>

#include "protocol/reply.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {

EncodeStage::EncodeStage(WorkerChannel& channel, long worker_pid)
    : channel_(channel), worker_pid_(worker_pid), thread_([this] { loop(); }) {}

EncodeStage::~EncodeStage() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

bool EncodeStage::wait_idle(Image& spare) {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [this] { return !job_; });
  std::swap(spare, done_);
  return !broken_;
}

void EncodeStage::start(DrawnRender render) {
  {
    std::lock_guard lock(mutex_);
    job_ = std::move(render);
  }
  wake_.notify_one();
}

void EncodeStage::loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    // A render handed over before the stop is still sent: the stop waits for it.
    wake_.wait(lock, [this] { return stop_ || job_; });
    if (!job_) return;
    DrawnRender& render = *job_;
    lock.unlock();
    const bool sent = finish(render);
    lock.lock();
    if (!sent) broken_ = true;
    done_ = std::move(render.image);
    job_.reset();
    idle_.notify_one();
  }
}

bool EncodeStage::finish(DrawnRender& render) {
  RenderResult& result = render.result;
  if (auto s = RenderService::encode_png_into(encoder_, render.image, render.options, result); !s)
    return channel_.send_error(s.error());
  return channel_.send_result(render_reply_body(result),
                              worker_stats_json({&result}, render.parse_ms, worker_pid_));
}

}  // namespace shadepipe::server
