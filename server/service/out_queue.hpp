// Bytes waiting to go out on one non-blocking descriptor: a client stream's replies, or the
// requests the supervisor forwards to a worker.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>

namespace shadepipe::server {

/// Bytes waiting to go out on one descriptor, kept in the pieces they came in (a header, a
/// blob) so a large image is never copied into a bigger buffer.
class OutQueue {
 public:
  enum class Status { done, blocked, broken };

  /// Appends one piece (nothing for an empty one).
  void push(std::string bytes) {
    if (bytes.empty()) return;
    bytes_ += bytes.size();
    chunks_.push_back(std::move(bytes));
  }
  bool empty() const { return chunks_.empty(); }
  /// Bytes not yet written.
  std::uint64_t bytes() const { return bytes_; }
  /// Drops every byte not yet written.
  void clear() {
    chunks_.clear();
    offset_ = 0;
    bytes_ = 0;
  }

  /// Writes as much as the descriptor takes without blocking (when it is non-blocking):
  /// done when nothing is left, blocked when the descriptor is full, broken when a write
  /// failed (errno tells why).
  Status flush(int fd);

 private:
  std::deque<std::string> chunks_;
  std::size_t offset_ = 0;  ///< bytes of the front chunk already written
  std::uint64_t bytes_ = 0;
};

}  // namespace shadepipe::server
