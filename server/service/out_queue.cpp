#include "service/out_queue.hpp"

#include <sys/uio.h>

#include <cerrno>

namespace shadepipe::server {

OutQueue::Status OutQueue::flush(int fd) {
  while (!chunks_.empty()) {
    iovec iov[64];
    int count = 0;
    for (auto it = chunks_.begin(); it != chunks_.end() && count < 64; ++it, ++count) {
      const std::size_t skip = count == 0 ? offset_ : 0;
      iov[count].iov_base = it->data() + skip;
      iov[count].iov_len = it->size() - skip;
    }
    const ssize_t n = ::writev(fd, iov, count);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return Status::blocked;
      return Status::broken;
    }
    std::size_t left = static_cast<std::size_t>(n);
    bytes_ -= left;
    while (left > 0) {
      const std::size_t in_front = chunks_.front().size() - offset_;
      if (left < in_front) {
        offset_ += left;
        break;
      }
      left -= in_front;
      chunks_.pop_front();
      offset_ = 0;
    }
  }
  return Status::done;
}

}  // namespace shadepipe::server
