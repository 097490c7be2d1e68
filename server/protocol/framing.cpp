#include "protocol/framing.hpp"

#include <algorithm>
#include <cassert>
#include <cstring>

namespace shadepipe::server {

std::string_view to_string(FrameErrorCode code) {
  switch (code) {
    case FrameErrorCode::header_too_large:
      return "header_too_large";
    case FrameErrorCode::message_too_large:
      return "limit_exceeded";
    case FrameErrorCode::truncated:
      return "truncated";
  }
  return "internal";
}

namespace {

bool all_whitespace(std::string_view s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; });
}

}  // namespace

FrameReader::FrameReader(FrameLimits limits) : limits_(limits) {}

void FrameReader::feed(std::string_view bytes) {
  assert(!finished_ && "FrameReader::feed after finish");
  compact();
  buffer_.append(bytes);
}

void FrameReader::finish() {
  finished_ = true;
}

bool FrameReader::done() const {
  return finished_ && end_reported_;
}

void FrameReader::compact() {
  // Drop consumed bytes once they are the larger part of the buffer, so memory stays
  // proportional to what is unconsumed and the copying stays amortised O(1) a byte.
  if (pos_ > 0 && pos_ >= buffer_.size() - pos_) {
    buffer_.erase(0, pos_);
    pos_ = 0;
  }
}

std::optional<FrameReader::Event> FrameReader::next() {
  for (;;) {
    switch (state_) {
      case State::header: {
        auto event = next_header();
        if (event || state_ == State::header) return event;
        break;  // skipped a line or switched to skipping: go on
      }
      case State::skipping_header: {
        const char* begin = buffer_.data() + pos_;
        const void* nl = std::memchr(begin, '\n', buffer_.size() - pos_);
        if (!nl) {
          pos_ = buffer_.size();
          scanned_ = 0;
          if (finished_) end_reported_ = true;  // reported when the limit was crossed
          return std::nullopt;
        }
        pos_ += static_cast<std::size_t>(static_cast<const char*>(nl) - begin) + 1;
        scanned_ = 0;
        state_ = State::header;
        break;
      }
      case State::skipping_blank: {
        const char* begin = buffer_.data() + pos_;
        const std::size_t avail = buffer_.size() - pos_;
        std::size_t i = 0;
        while (i < avail && (begin[i] == ' ' || begin[i] == '\t' || begin[i] == '\r')) ++i;
        pos_ += i;
        if (i == avail) {
          if (finished_) end_reported_ = true;  // trailing whitespace is not a message
          return std::nullopt;
        }
        if (begin[i] == '\n') {
          ++pos_;
          state_ = State::header;
          break;
        }
        state_ = State::skipping_header;
        return header_too_large();
      }
      case State::awaiting_lengths:
        return std::nullopt;
      case State::failed_pending: {
        state_ = skip_left_ > 0 ? State::skipping_blobs : State::header;
        return Failure{FrameErrorCode::message_too_large, std::move(pending_failure_), true};
      }
      case State::blobs: {
        auto event = next_blobs();
        if (event || state_ == State::blobs) return event;
        break;
      }
      case State::skipping_blobs: {
        const std::uint64_t n = std::min<std::uint64_t>(skip_left_, buffer_.size() - pos_);
        pos_ += static_cast<std::size_t>(n);
        skip_left_ -= n;
        if (skip_left_ > 0) {
          if (finished_) end_reported_ = true;
          return std::nullopt;
        }
        state_ = State::header;
        break;
      }
    }
  }
}

FrameReader::Failure FrameReader::header_too_large() const {
  return Failure{FrameErrorCode::header_too_large,
                 "the header line is longer than the limit of " +
                     std::to_string(limits_.max_header_bytes) +
                     " bytes (the server's --max-header-bytes); it was skipped up to its end "
                     "of line",
                 false};
}

std::optional<FrameReader::Event> FrameReader::next_header() {
  for (;;) {
    const std::size_t avail = buffer_.size() - pos_;
    const char* begin = buffer_.data() + pos_;
    const void* nl = std::memchr(begin + scanned_, '\n', avail - scanned_);
    if (!nl) {
      scanned_ = avail;
      // A "\r" at the end may begin the line's "\r\n", which is not part of the header: a
      // line is over the limit only by what cannot be its terminator.
      const std::size_t so_far = avail > 0 && begin[avail - 1] == '\r' ? avail - 1 : avail;
      if (so_far > limits_.max_header_bytes) {
        pos_ = buffer_.size();
        scanned_ = 0;
        if (all_whitespace({begin, avail})) {
          // Blank so far, so nothing worth keeping: drop it as it comes, and decide when the
          // line ends (blank: skipped) or shows a header byte (over the limit).
          state_ = State::skipping_blank;
          return std::nullopt;
        }
        state_ = State::skipping_header;
        return header_too_large();
      }
      if (finished_ && !end_reported_) {
        end_reported_ = true;
        const std::string_view rest(begin, avail);
        pos_ = buffer_.size();
        scanned_ = 0;
        if (!all_whitespace(rest)) {
          return Failure{FrameErrorCode::truncated,
                         "the stream ended inside a header line (" + std::to_string(avail) +
                             " bytes without a terminating \"\\n\")",
                         false};
        }
      }
      return std::nullopt;
    }
    std::size_t len = static_cast<std::size_t>(static_cast<const char*>(nl) - begin);
    const std::size_t consumed = len + 1;
    if (len > 0 && begin[len - 1] == '\r') --len;
    const std::string_view line(begin, len);
    pos_ += consumed;
    scanned_ = 0;
    if (all_whitespace(line)) continue;
    if (len > limits_.max_header_bytes) {
      return Failure{FrameErrorCode::header_too_large,
                     "the header line is " + std::to_string(len) +
                         " bytes long, over the limit of " +
                         std::to_string(limits_.max_header_bytes) +
                         " bytes (the server's --max-header-bytes); it was skipped",
                     false};
    }
    header_bytes_ = consumed;
    state_ = State::awaiting_lengths;
    return Header{std::string(line)};
  }
}

void FrameReader::expect_blobs(std::span<const std::uint64_t> lengths) {
  assert(state_ == State::awaiting_lengths && "expect_blobs without a Header");
  std::uint64_t total = 0;
  bool overflow = false;
  for (std::uint64_t n : lengths) {
    if (n > UINT64_MAX - total) overflow = true;
    total = overflow ? UINT64_MAX : total + n;
  }
  const std::uint64_t room =
      limits_.max_message_bytes > header_bytes_ ? limits_.max_message_bytes - header_bytes_ : 0;
  if (overflow || total > room) {
    pending_failure_ = "the header declares " + std::to_string(total) +
                       " blob bytes, which takes the message past the limit of " +
                       std::to_string(limits_.max_message_bytes) +
                       " bytes (the server's --max-request-bytes); the blobs were skipped";
    skip_left_ = total;
    state_ = State::failed_pending;
    return;
  }
  lengths_.assign(lengths.begin(), lengths.end());
  blobs_.assign(lengths_.size(), std::string());
  current_ = 0;
  state_ = State::blobs;
}

std::optional<FrameReader::Event> FrameReader::next_blobs() {
  while (current_ < lengths_.size()) {
    std::string& blob = blobs_[current_];
    const std::uint64_t want = lengths_[current_] - blob.size();
    const std::size_t n =
        static_cast<std::size_t>(std::min<std::uint64_t>(want, buffer_.size() - pos_));
    blob.append(buffer_, pos_, n);
    pos_ += n;
    if (blob.size() == lengths_[current_]) {
      ++current_;
      continue;
    }
    if (!finished_) return std::nullopt;
    std::uint64_t declared = 0, got = 0;
    for (std::uint64_t l : lengths_) declared += l;
    for (const std::string& b : blobs_) got += b.size();
    end_reported_ = true;
    state_ = State::header;
    blobs_.clear();
    lengths_.clear();
    return Failure{FrameErrorCode::truncated,
                   "the stream ended after " + std::to_string(got) + " of the " +
                       std::to_string(declared) + " blob bytes the header declared",
                   true};
  }
  Message message{std::move(blobs_)};
  blobs_.clear();
  lengths_.clear();
  state_ = State::header;
  return message;
}

std::string frame_message(std::string_view header, std::span<const std::string> blobs) {
  assert(header.find('\n') == std::string_view::npos && "a header is one line");
  std::size_t size = header.size() + 1;
  for (const std::string& b : blobs) size += b.size();
  std::string out;
  out.reserve(size);
  out.append(header);
  out.push_back('\n');
  for (const std::string& b : blobs) out.append(b);
  return out;
}

}  // namespace shadepipe::server
