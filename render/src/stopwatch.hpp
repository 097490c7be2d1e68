// The steady-clock milliseconds that RenderStats' timings are made of, shared by the frame
// loop and the caches it times (programs, meshes).
#pragma once

#include <chrono>

namespace shadepipe::detail {

/// Started when made; ms() is the time since then.
class Stopwatch {
 public:
  double ms() const {
    return std::chrono::duration<double, std::milli>(Clock::now() - start_).count();
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_ = Clock::now();
};

}  // namespace shadepipe::detail
