// The wire framing of api/PROTOCOL.md#framing, as a byte-level state machine.
//
// A message is one header line ended by "\n", followed by zero or more binary blobs whose
// byte lengths the header lists. Only the header's reader knows how to find those lengths
// (it is JSON, and this class knows nothing of JSON), so reading is a small conversation:
// next() yields a Header; the caller parses it and answers with expect_blobs(lengths); next()
// then yields the Message once every blob byte has arrived. The same class reads client
// streams and the supervisor <-> worker socketpairs.
//
// Every failure keeps the stream usable where that is possible at all: a header line over
// the limit is skipped up to its "\n", blobs past the limit are skipped by their declared
// length, and the end of the stream in the middle of a message is reported once. The class
// does no I/O and holds no file descriptors, so it is tested byte by byte without sockets.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace shadepipe::server {

/// Size bounds of one message.
struct FrameLimits {
  std::size_t max_header_bytes = std::size_t{1} << 20;        ///< one header line, without its "\n"
  std::uint64_t max_message_bytes = std::uint64_t{64} << 20;  ///< header and blobs together
};

/// Why a message could not be framed. The spellings are the protocol's error codes.
enum class FrameErrorCode {
  header_too_large,   ///< a header line longer than FrameLimits::max_header_bytes
  message_too_large,  ///< the declared blobs take the message past max_message_bytes
  truncated,          ///< the stream ended inside a message
};

/// "header_too_large", "limit_exceeded" (for message_too_large) or "truncated".
std::string_view to_string(FrameErrorCode code);

/// Splits a byte stream into messages. Feed it bytes as they arrive, then drain next().
class FrameReader {
 public:
  /// A complete header line, without its "\n" (and without a "\r" before it). Empty and
  /// all-whitespace lines between messages are skipped, never reported.
  struct Header {
    std::string text;
  };
  /// The blobs of the last Header, complete, in the order expect_blobs listed them.
  struct Message {
    std::vector<std::string> blobs;
  };
  /// A message that could not be framed. `after_header` says whether it belongs to the last
  /// Header (the caller knows that message's id) or to bytes that never made a header.
  struct Failure {
    FrameErrorCode code;
    std::string message;
    bool after_header = false;
  };
  using Event = std::variant<Header, Message, Failure>;

  explicit FrameReader(FrameLimits limits = {});

  /// Appends bytes that arrived from the stream.
  void feed(std::string_view bytes);
  /// Says that the stream has ended: whatever is left is a truncated message (reported once
  /// by next(); trailing whitespace is not a message).
  void finish();

  /// The next event, or nullopt when more bytes are needed (or the stream is done). After a
  /// Header it returns nullopt until expect_blobs() is called.
  std::optional<Event> next();

  /// Answers the last Header: the byte lengths of the blobs that follow it (empty for none).
  /// When they would take the message past max_message_bytes, the next event is a Failure
  /// (message_too_large) and the declared bytes are skipped, so the stream stays in step.
  void expect_blobs(std::span<const std::uint64_t> lengths);

  /// Whether a Header awaits expect_blobs().
  bool awaiting_blob_lengths() const { return state_ == State::awaiting_lengths; }
  /// Whether finish() was called and every event has been taken.
  bool done() const;
  /// Bytes held and not yet returned in an event.
  std::size_t buffered() const { return buffer_.size() - pos_; }

  const FrameLimits& limits() const { return limits_; }

 private:
  enum class State {
    header,            ///< looking for the end of a header line
    skipping_header,   ///< discarding an oversized header up to its "\n"
    skipping_blank,    ///< discarding a blank line past the header limit (it may not stay blank)
    awaiting_lengths,  ///< a Header was returned; waiting for expect_blobs
    blobs,             ///< collecting blob bytes
    skipping_blobs,    ///< discarding the declared bytes of a refused message
    failed_pending,    ///< a message_too_large Failure is due
  };

  std::optional<Event> next_header();
  std::optional<Event> next_blobs();
  Failure header_too_large() const;  ///< for a line found over the limit before its "\n"
  void compact();

  FrameLimits limits_;
  State state_ = State::header;
  std::string buffer_;
  std::size_t pos_ = 0;                 ///< first unconsumed byte of buffer_
  std::size_t scanned_ = 0;             ///< bytes after pos_ already searched for "\n"
  std::uint64_t header_bytes_ = 0;      ///< size of the last header, for the message limit
  std::vector<std::uint64_t> lengths_;  ///< declared blob lengths of the current message
  std::vector<std::string> blobs_;      ///< one per declared length, filled in order
  std::size_t current_ = 0;             ///< the blob being filled
  std::uint64_t skip_left_ = 0;         ///< bytes still to discard in skipping_blobs
  std::string pending_failure_;         ///< message of the due message_too_large Failure
  bool finished_ = false;
  bool end_reported_ = false;
};

/// Serialises a message: `header` (one line, which must not contain "\n"), a "\n", then the
/// blobs back to back. For tests and the worker; the supervisor writes in pieces.
std::string frame_message(std::string_view header, std::span<const std::string> blobs = {});

}  // namespace shadepipe::server
