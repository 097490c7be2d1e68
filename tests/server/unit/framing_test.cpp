// FrameReader: the protocol's framing, byte by byte, without sockets or JSON. Every case is
// also fed one byte at a time, since a stream may split anywhere.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "protocol/framing.hpp"

namespace shadepipe::server {
namespace {

using Event = FrameReader::Event;

/// What the reader produced, flattened for comparison: "H:text", "M:blob|blob", "F:code".
struct Transcript {
  std::vector<std::string> events;
  std::vector<std::string> failure_messages;
};

/// Feeds `input` in pieces of `step` bytes (0: all at once), answering each header with the
/// blob lengths `lengths_for` gives, then finishes the stream when `finish`.
template <class LengthsFor>
Transcript run(const std::string& input, std::size_t step, LengthsFor lengths_for,
               FrameLimits limits = {}, bool finish = true) {
  FrameReader reader(limits);
  Transcript t;
  auto drain = [&] {
    while (auto event = reader.next()) {
      if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
        t.events.push_back("H:" + h->text);
        const std::vector<std::uint64_t> lengths = lengths_for(h->text);
        reader.expect_blobs(lengths);
      } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
        std::string joined;
        for (std::size_t i = 0; i < m->blobs.size(); ++i) joined += (i ? "|" : "") + m->blobs[i];
        t.events.push_back("M:" + joined);
      } else {
        const auto& f = std::get<FrameReader::Failure>(*event);
        t.events.push_back(std::string("F:") + std::string(to_string(f.code)) +
                           (f.after_header ? "+" : ""));
        t.failure_messages.push_back(f.message);
      }
    }
  };
  if (step == 0) step = input.size() + 1;
  for (std::size_t i = 0; i < input.size(); i += step) {
    reader.feed(std::string_view(input).substr(i, step));
    drain();
  }
  if (finish) {
    reader.finish();
    drain();
    EXPECT_TRUE(reader.done());
  }
  return t;
}

std::vector<std::uint64_t> none(const std::string&) {
  return {};
}

/// Headers of the form "n,n,n" declare blobs of those lengths; anything else none.
std::vector<std::uint64_t> csv(const std::string& header) {
  std::vector<std::uint64_t> out;
  std::size_t pos = 0;
  while (pos < header.size()) {
    const std::size_t comma = header.find(',', pos);
    const std::string part = header.substr(pos, comma - pos);
    if (part.empty() || part.find_first_not_of("0123456789") != std::string::npos) return {};
    out.push_back(std::stoull(part));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

void expect_both_ways(const std::string& input, const std::vector<std::string>& expected,
                      FrameLimits limits = {}) {
  EXPECT_EQ(run(input, 0, csv, limits).events, expected) << "all at once";
  EXPECT_EQ(run(input, 1, csv, limits).events, expected) << "one byte at a time";
  EXPECT_EQ(run(input, 7, csv, limits).events, expected) << "seven bytes at a time";
}

TEST(Framing, HeadersWithoutBlobs) {
  expect_both_ways("{\"a\":1}\n{\"b\":2}\n", {"H:{\"a\":1}", "M:", "H:{\"b\":2}", "M:"});
}

TEST(Framing, CarriageReturnAndBlankLinesBetweenMessages) {
  expect_both_ways("\n\r\n  \t\nx\r\n\ny\n", {"H:x", "M:", "H:y", "M:"});
}

TEST(Framing, BlobsFollowTheirHeaderAndMayHoldNewlines) {
  expect_both_ways("3,0,2\nab\n\n{\nnext\n", {"H:3,0,2", "M:ab\n||\n{", "H:next", "M:"});
}

TEST(Framing, HeaderAtTheLimitPassesOneByteMoreIsSkipped) {
  const FrameLimits limits{8, 1 << 20};
  expect_both_ways("abcdefgh\nabcdefghi\nok\n",
                   {"H:abcdefgh", "M:", "F:header_too_large", "H:ok", "M:"}, limits);
}

TEST(Framing, CrOfACrlfSplitFromItsLfDoesNotCountAgainstTheLimit) {
  // Found by fuzz/fuzz_framing: a header of exactly the limit, whose "\r" arrived without
  // its "\n", was refused in pieces but accepted whole (fuzz/regressions/framing).
  const FrameLimits limits{8, 1 << 20};
  expect_both_ways("abcdefgh\r\nok\n", {"H:abcdefgh", "M:", "H:ok", "M:"}, limits);
}

TEST(Framing, BlankLinePastTheLimitIsDroppedAsItComes) {
  // Found by fuzz/fuzz_framing: whitespace without a "\n" was buffered without bound.
  const FrameLimits limits{8, 1 << 20};
  FrameReader reader(limits);
  for (int i = 0; i < 1000; ++i) {
    reader.feed("  \t \r ");
    EXPECT_FALSE(reader.next());
    ASSERT_LE(reader.buffered(), limits.max_header_bytes + 1);
  }
  reader.feed("\nok\n");
  ASSERT_TRUE(std::holds_alternative<FrameReader::Header>(*reader.next()));
  // Blank, then a header byte on the same line: the line is over the limit, in any split.
  const std::string blank(20, ' ');
  expect_both_ways(blank + "\n" + blank + "x\nok\n" + blank, {"F:header_too_large", "H:ok", "M:"},
                   limits);
}

TEST(Framing, OversizedHeaderIsReportedOnceAndSkippedToItsNewline) {
  const FrameLimits limits{16, 1 << 20};
  const std::string huge(1000, 'x');
  const auto t = run(huge + "\nok\n", 5, csv, limits);
  EXPECT_EQ(t.events, (std::vector<std::string>{"F:header_too_large", "H:ok", "M:"}));
  EXPECT_NE(t.failure_messages[0].find("--max-header-bytes"), std::string::npos);
}

TEST(Framing, OversizedHeaderAtEndOfStreamIsReportedOnce) {
  const FrameLimits limits{16, 1 << 20};
  EXPECT_EQ(run(std::string(100, 'x'), 3, csv, limits).events,
            (std::vector<std::string>{"F:header_too_large"}));
}

TEST(Framing, BlobsPastTheMessageLimitAreSkippedInStep) {
  // "10\n" is 3 bytes, so 10 blob bytes make 13 > 12; "9\n" + 9 = 11 <= 12 passes.
  const FrameLimits limits{100, 12};
  expect_both_ways("10\n0123456789next\n9\nabcdefghi",
                   {"H:10", "F:limit_exceeded+", "H:next", "M:", "H:9", "M:abcdefghi"}, limits);
}

TEST(Framing, LengthsThatOverflowAreRefused) {
  FrameReader reader;
  reader.feed("h\n");
  ASSERT_TRUE(std::holds_alternative<FrameReader::Header>(*reader.next()));
  const std::vector<std::uint64_t> lengths{UINT64_MAX, 2};
  reader.expect_blobs(lengths);
  const auto event = reader.next();
  ASSERT_TRUE(event && std::holds_alternative<FrameReader::Failure>(*event));
  EXPECT_EQ(std::get<FrameReader::Failure>(*event).code, FrameErrorCode::message_too_large);
}

TEST(Framing, StreamEndingInsideAHeader) {
  const auto t = run("ok\n{\"id\": 3, \"wid", 4, csv);
  EXPECT_EQ(t.events, (std::vector<std::string>{"H:ok", "M:", "F:truncated"}));
  EXPECT_NE(t.failure_messages[0].find("header line"), std::string::npos);
}

TEST(Framing, StreamEndingInsideABlobNamesTheCounts) {
  const auto t = run("5,5\nabcdefg", 2, csv);
  EXPECT_EQ(t.events, (std::vector<std::string>{"H:5,5", "F:truncated+"}));
  EXPECT_NE(t.failure_messages[0].find("7 of the 10"), std::string::npos);
}

TEST(Framing, TrailingWhitespaceIsNotAMessage) {
  EXPECT_EQ(run("a\n \r\n\t ", 1, csv).events, (std::vector<std::string>{"H:a", "M:"}));
}

TEST(Framing, EmptyStream) {
  EXPECT_TRUE(run("", 1, csv).events.empty());
}

TEST(Framing, WaitsForBlobLengthsAfterAHeader) {
  FrameReader reader;
  reader.feed("a\nb\n");
  ASSERT_TRUE(std::holds_alternative<FrameReader::Header>(*reader.next()));
  EXPECT_TRUE(reader.awaiting_blob_lengths());
  EXPECT_FALSE(reader.next().has_value());
  reader.expect_blobs({});
  EXPECT_FALSE(reader.awaiting_blob_lengths());
  EXPECT_TRUE(std::holds_alternative<FrameReader::Message>(*reader.next()));
  EXPECT_EQ(std::get<FrameReader::Header>(*reader.next()).text, "b");
}

TEST(Framing, NothingIsDoneBeforeFinish) {
  const auto t = run("a\n", 0, none, {}, false);
  EXPECT_EQ(t.events, (std::vector<std::string>{"H:a", "M:"}));
}

TEST(Framing, LargeBlobInManyPiecesKeepsMemoryBounded) {
  const std::string blob(1 << 20, 'z');
  FrameReader reader;
  reader.feed(std::to_string(blob.size()) + "\n");
  ASSERT_TRUE(std::holds_alternative<FrameReader::Header>(*reader.next()));
  const std::vector<std::uint64_t> lengths{blob.size()};
  reader.expect_blobs(lengths);
  std::size_t most_buffered = 0;
  for (std::size_t i = 0; i < blob.size(); i += 4096) {
    reader.feed(std::string_view(blob).substr(i, 4096));
    if (auto event = reader.next()) {
      ASSERT_TRUE(std::holds_alternative<FrameReader::Message>(*event));
      EXPECT_EQ(std::get<FrameReader::Message>(*event).blobs.at(0), blob);
    }
    most_buffered = std::max(most_buffered, reader.buffered());
  }
  EXPECT_LE(most_buffered, 4096u);
}

TEST(Framing, FrameMessageRoundTrips) {
  const std::vector<std::string> blobs{"\n\n", "", "xyz"};
  const std::string bytes = frame_message("2,0,3", blobs);
  EXPECT_EQ(bytes, "2,0,3\n\n\nxyz");
  EXPECT_EQ(run(bytes, 1, csv).events, (std::vector<std::string>{"H:2,0,3", "M:\n\n||xyz"}));
}

TEST(Framing, ErrorCodeSpellingsAreTheProtocols) {
  EXPECT_EQ(to_string(FrameErrorCode::header_too_large), "header_too_large");
  EXPECT_EQ(to_string(FrameErrorCode::message_too_large), "limit_exceeded");
  EXPECT_EQ(to_string(FrameErrorCode::truncated), "truncated");
}

}  // namespace
}  // namespace shadepipe::server
