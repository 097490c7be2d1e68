// libFuzzer target: the wire framing (server/protocol/framing.hpp) on arbitrary byte streams.
//
// Input: 3 bytes of settings, then the stream.
//   byte 0  bit 7: small limits (bytes 1 and 2 give them); bit 6: leave the stream open (no
//           finish); bits 0-5: the seed of the chunk sizes.
//   byte 1  max_header_bytes - 1 under small limits (1..256)
//   byte 2  max_message_bytes - max_header_bytes under small limits (0..1020)
// Each header is answered as the supervisor answers it: checked as UTF-8, parsed with
// parse_json_text and its "blobs" read with declared_blob_lengths (none when it fails).
//
// The stream is read twice, in one piece and in pseudo-random chunks (a stream may split
// anywhere), and the two transcripts must be equal. Also checked: every Message carries the
// blob lengths its header declared, the reader is done() after finish(), and between chunks
// it holds no more than one header line's worth of bytes (max_header_bytes + a "\r").
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <shadepipe/json/json_text.hpp>

#include "fuzz_support.hpp"
#include "protocol/framing.hpp"
#include "protocol/reply.hpp"

namespace {

using shadepipe::fuzz::check;
using namespace shadepipe;
using namespace shadepipe::server;

std::vector<std::uint64_t> lengths_for(const std::string& header) {
  if (first_invalid_utf8(header) != header.size()) return {};
  JsonLimits limits;
  limits.max_bytes = std::size_t{1} << 20;
  auto doc = parse_json_text(header, limits);
  if (!doc || !doc->is_object()) return {};
  return declared_blob_lengths(doc.value());
}

struct Transcript {
  std::vector<std::string> events;
  bool operator==(const Transcript&) const = default;
};

/// Feeds `stream` in pieces (sizes from `seed`; 0: all at once) and drains after each.
Transcript read(std::string_view stream, const FrameLimits& limits, unsigned seed, bool finish) {
  FrameReader reader(limits);
  Transcript t;
  std::vector<std::uint64_t> declared;
  auto drain = [&] {
    while (auto event = reader.next()) {
      if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
        t.events.push_back("H:" + h->text);
        declared = lengths_for(h->text);
        reader.expect_blobs(declared);
      } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
        check(m->blobs.size() == declared.size(), "a message has as many blobs as declared");
        std::string joined = "M";
        for (std::size_t i = 0; i < m->blobs.size(); ++i) {
          check(m->blobs[i].size() == declared[i], "a blob has its declared length");
          joined += ":" + std::to_string(m->blobs[i].size()) + ":" + m->blobs[i];
        }
        t.events.push_back(joined);
      } else {
        const auto& f = std::get<FrameReader::Failure>(*event);
        check(!f.message.empty(), "a failure says what happened");
        t.events.push_back("F:" + std::string(to_string(f.code)) + (f.after_header ? "+" : ""));
      }
      check(!reader.awaiting_blob_lengths(), "expect_blobs answered the header");
    }
  };
  std::uint32_t state = seed * 2654435761u + 1;
  std::size_t pos = 0;
  while (pos < stream.size()) {
    std::size_t n = stream.size() - pos;
    if (seed != 0) {
      state ^= state << 13;
      state ^= state >> 17;
      state ^= state << 5;
      static constexpr std::size_t kSizes[] = {1, 1, 2, 3, 5, 8, 17, 64};
      n = std::min(n, kSizes[state % 8]);
    }
    reader.feed(stream.substr(pos, n));
    pos += n;
    drain();
    if (seed != 0)
      check(reader.buffered() <= limits.max_header_bytes + 1,
            "between chunks the reader holds at most one header line");
  }
  if (finish) {
    reader.finish();
    drain();
    check(reader.done(), "the reader is done after finish() and a drain");
    check(!reader.next(), "nothing follows done()");
  }
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  const std::uint8_t flags = data[0];
  FrameLimits limits;
  if (flags & 0x80) {
    limits.max_header_bytes = 1 + std::size_t{data[1]};
    limits.max_message_bytes = limits.max_header_bytes + std::uint64_t{data[2]} * 4;
  }
  const bool finish = (flags & 0x40) == 0;
  const std::string_view stream(reinterpret_cast<const char*>(data) + 3, size - 3);
  const Transcript whole = read(stream, limits, 0, finish);
  const Transcript pieces = read(stream, limits, 1u + (flags & 0x3fu), finish);
  if (whole != pieces) {
    for (const auto* t : {&whole, &pieces}) {
      std::fprintf(stderr, "%s:\n", t == &whole ? "in one piece" : "in chunks");
      for (const std::string& e : t->events) std::fprintf(stderr, "  %s\n", e.c_str());
    }
  }
  check(whole == pieces, "the transcript does not depend on how the stream is split");
  return 0;
}
