// The fast PNG level's deflate.
//
// Why our own compressor: on a GPU the draw of a typical scene takes a fraction of a
// millisecond and the encode is the whole frame; libdeflate's fastest level spends most of
// its time in a hash-chain match search that, on filtered scanlines of a render, finds
// mostly what three fixed distances find: the byte before (a flat background, any row equal
// to the one above under the Up filter, which filters to zeros), the pixel before and the
// row before (a residual pattern that repeats). So this compressor does two things:
//
//  1. Finds matches at those three distances only, eight bytes at a time (a word compared
//     with the word d bytes earlier: its equal top bytes start a match, extended a word at a
//     time up to 258 bytes), and counts the literals between them in four interleaved
//     histograms (a run of one literal value would otherwise serialise on one counter).
//  2. Builds one Huffman code from those counts (literal/length code limited to 12 bits, so
//     four literals fit the 64-bit bit buffer between flushes) and writes one final dynamic
//     block: literals four at a time through a table, each match as precomputed bits.
//
// The output is an ordinary zlib stream (every inflater reads it); on renders its size is
// about that of zlib's run-length strategy (Z_RLE) and of zlib's level 1, in about two
// thirds of the time of libdeflate's level 1 (BENCHMARKS.md).
#include "image/fast_deflate.hpp"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>

namespace shadepipe::fast_deflate {
namespace {

constexpr int kLitLenSymbols = 286;  // 0..255 literals, 256 end of block, 257..285 lengths
constexpr int kEndOfBlock = 256;
constexpr int kMaxLitLenBits = 12;  // four codes + 7 pending bits fit 55 of 64 bits
constexpr int kDistanceSymbols = 30;
constexpr int kMaxDistanceBits = 15;
constexpr std::size_t kMaxDistance = 32768;
constexpr int kCodeLengthSymbols = 19;
constexpr int kMaxCodeLengthBits = 7;
constexpr std::size_t kMinRun = 8;  // shorter runs are cheaper as literals of a skewed code
constexpr std::size_t kMaxMatch = 258;
constexpr std::size_t kHeaderBound = 2 + 320;  // zlib header; block header at most ~300 bytes

/// Little-endian 64-bit load: byte i of the input is bits 8i..8i+7 on every host.
std::uint64_t load_le(const std::uint8_t* p) {
  std::uint64_t w = 0;
  std::memcpy(&w, p, sizeof w);
  if constexpr (std::endian::native == std::endian::big) w = __builtin_bswap64(w);
  return w;
}

void store_le(std::uint8_t* p, std::uint64_t w) {
  if constexpr (std::endian::native == std::endian::big) w = __builtin_bswap64(w);
  std::memcpy(p, &w, sizeof w);
}

/// LSB-first bit writer with a 64-bit buffer. After flush() fewer than 8 bits are pending,
/// so up to 56 bits may be put between flushes. Writes 8 bytes at a time: the output needs
/// 8 bytes of slack past the last byte it keeps.
class BitWriter {
 public:
  explicit BitWriter(std::uint8_t* out) : out_(out) {}
  void put(std::uint64_t bits, unsigned count) {
    buffer_ |= bits << pending_;
    pending_ += count;
  }
  void flush() {
    store_le(out_, buffer_);
    out_ += pending_ >> 3;
    buffer_ = pending_ >= 8 ? buffer_ >> (pending_ & ~7u) : buffer_;
    pending_ &= 7;
  }
  /// Flushes and pads the last byte with zero bits; returns the end of the output.
  std::uint8_t* finish() {
    flush();
    if (pending_ > 0) {
      *out_++ = static_cast<std::uint8_t>(buffer_);
      buffer_ = 0;
      pending_ = 0;
    }
    return out_;
  }

 private:
  std::uint8_t* out_;
  std::uint64_t buffer_ = 0;
  unsigned pending_ = 0;
};

/// Code lengths of a Huffman code for `freq` (0 for an unused symbol), none longer than
/// max_bits: an optimal code (two-queue construction over the sorted counts), with the
/// counts halved and the code rebuilt while it is too deep. At least two symbols must be
/// used.
template <std::size_t N>
std::array<std::uint8_t, N> code_lengths(std::array<std::uint64_t, N> freq, int max_bits) {
  std::array<std::uint8_t, N> lengths{};
  for (;;) {
    std::array<int, N> leaves{};
    std::size_t m = 0;
    for (std::size_t s = 0; s < N; ++s)
      if (freq[s] > 0) leaves[m++] = static_cast<int>(s);
    std::sort(leaves.begin(), leaves.begin() + static_cast<std::ptrdiff_t>(m),
              [&](int a, int b) { return freq[a] != freq[b] ? freq[a] < freq[b] : a < b; });
    // Nodes 0..m-1 are the sorted leaves, m..2m-2 the internal nodes in creation order
    // (their weights never decrease, so they form the second queue).
    std::array<std::uint64_t, 2 * N> weight{};
    std::array<int, 2 * N> parent{};
    for (std::size_t i = 0; i < m; ++i) weight[i] = freq[leaves[i]];
    std::size_t leaf = 0, internal = m;
    auto take = [&](std::size_t next) {
      const bool from_leaf = leaf < m && (internal >= next || weight[leaf] <= weight[internal]);
      return from_leaf ? leaf++ : internal++;
    };
    for (std::size_t next = m; next < 2 * m - 1; ++next) {
      const std::size_t a = take(next), b = take(next);
      weight[next] = weight[a] + weight[b];
      parent[a] = parent[b] = static_cast<int>(next);
    }
    std::array<int, 2 * N> depth{};
    int deepest = 0;
    for (std::size_t x = 2 * m - 2; x-- > 0;) {
      depth[x] = depth[static_cast<std::size_t>(parent[x])] + 1;
      deepest = std::max(deepest, depth[x]);
    }
    if (deepest <= max_bits) {
      for (std::size_t i = 0; i < m; ++i)
        lengths[static_cast<std::size_t>(leaves[i])] = static_cast<std::uint8_t>(depth[i]);
      return lengths;
    }
    for (auto& f : freq)
      if (f > 0) f = (f >> 1) | 1;
  }
}

/// Canonical codes (RFC 1951 3.2.2) for `lengths`, bit-reversed for the LSB-first writer.
template <std::size_t N>
std::array<std::uint16_t, N> canonical_codes(const std::array<std::uint8_t, N>& lengths) {
  std::array<unsigned, 16> count{}, next{};
  for (const auto l : lengths) ++count[l];
  count[0] = 0;
  unsigned code = 0;
  for (int bits = 1; bits < 16; ++bits) {
    code = (code + count[bits - 1]) << 1;
    next[bits] = code;
  }
  std::array<std::uint16_t, N> codes{};
  for (std::size_t s = 0; s < N; ++s) {
    const unsigned l = lengths[s];
    if (l == 0) continue;
    const unsigned c = next[l]++;
    unsigned reversed = 0;
    for (unsigned b = 0; b < l; ++b) reversed |= ((c >> b) & 1u) << (l - 1 - b);
    codes[s] = static_cast<std::uint16_t>(reversed);
  }
  return codes;
}

/// The length symbol (257..285), its extra bits and their count for a match length 3..258.
struct LengthCode {
  int symbol;
  unsigned extra_bits;
  unsigned extra;
};

LengthCode length_code(unsigned length) {
  static constexpr std::array<unsigned short, 29> kBase = {
      3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
      31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
  static constexpr std::array<unsigned char, 29> kExtra = {
      0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
  // The code index of every length, computed once at compile time.
  static constexpr auto kIndex = [] {
    std::array<unsigned char, kMaxMatch + 1> index{};
    for (unsigned l = 3, i = 0; l <= kMaxMatch; ++l) {
      while (i + 1 < kBase.size() && kBase[i + 1] <= l) ++i;
      index[l] = static_cast<unsigned char>(i);
    }
    return index;
  }();
  const std::size_t i = kIndex[length];
  return {257 + static_cast<int>(i), kExtra[i], length - kBase[i]};
}

/// The distance symbol (0..29), its extra bits and their count for a distance 1..32768.
LengthCode distance_code(std::size_t distance) {
  int symbol = 0;
  unsigned extra_bits = 0;
  std::size_t base = 1;
  // Symbols 0..3 are distances 1..4; then each pair of symbols doubles the span.
  if (distance <= 4) return {static_cast<int>(distance - 1), 0, 0};
  for (symbol = 4, extra_bits = 1, base = 5;; symbol += 2, ++extra_bits) {
    const std::size_t span = std::size_t{1} << extra_bits;
    if (distance < base + span) break;
    if (distance < base + 2 * span) {
      ++symbol;
      base += span;
      break;
    }
    base += 2 * span;
  }
  return {symbol, extra_bits, static_cast<unsigned>(distance - base)};
}

/// The match lengths a run of `length` (>= 3) bytes is written as: 258 at a time, the last
/// two shortened so that none is below 3.
template <typename F>
void for_each_match(std::size_t length, F&& f) {
  while (length > 0) {
    std::size_t take = std::min(length, kMaxMatch);
    if (length - take > 0 && length - take < 3) take = length - 3;
    f(static_cast<unsigned>(take));
    length -= take;
  }
}

/// The length of the match at distance d starting at `start`, the first `known` bytes of
/// which are known to match, up to kMaxMatch (a longer one is found again where this one
/// ends): eight bytes at a time, then byte by byte near the end.
std::size_t extend(const std::uint8_t* in, std::size_t n, std::size_t start, std::size_t known,
                   std::size_t d) {
  n = std::min(n, start + kMaxMatch);
  std::size_t j = start + known;
  for (;;) {
    if (j + 8 > n) {
      while (j < n && in[j] == in[j - d]) ++j;
      return j - start;
    }
    const std::uint64_t y = load_le(in + j) ^ load_le(in + j - d);
    if (y != 0) return j + (static_cast<std::size_t>(std::countr_zero(y)) >> 3) - start;
    j += 8;
  }
}

/// Appends (start, length, distance index) of the matches found to `runs`, in order: at
/// each word, for each candidate distance, the bytes at the top of the word that equal
/// the bytes `distance` earlier begin a match, extended up to kMaxMatch; the longest of at
/// least kMinRun bytes is taken (the first to reach kMaxMatch: distance 1 on a flat
/// background, checked first, so that a long run is read once).
void find_runs(const std::uint8_t* in, std::size_t n, const std::vector<std::size_t>& distances,
               std::vector<std::uint32_t>& runs) {
  runs.clear();
  std::size_t i = 1;
  while (i + 8 <= n) {
    std::size_t best_start = 0, best_length = 0, best = 0;
    for (std::size_t k = 0; k < distances.size(); ++k) {
      const std::size_t d = distances[k];
      if (d > i) break;  // ascending: the rest reach before the input too
      const std::uint64_t x = load_le(in + i) ^ load_le(in + i - d);
      const auto equal_top = x == 0 ? 8 : static_cast<std::size_t>(std::countl_zero(x)) >> 3;
      if (equal_top == 0) continue;
      const std::size_t start = i + 8 - equal_top;
      const std::size_t length = extend(in, n, start, equal_top, d);
      if (length > best_length) {
        best_start = start;
        best_length = length;
        best = k;
        if (length == kMaxMatch) break;  // none can be longer
      }
    }
    if (best_length < kMinRun) {
      i += 8;
      continue;
    }
    runs.push_back(static_cast<std::uint32_t>(best_start));
    runs.push_back(static_cast<std::uint32_t>(best_length));
    runs.push_back(static_cast<std::uint32_t>(best));
    i = best_start + best_length;
  }
}

/// Adds the literals in[a, b) to the four interleaved histograms.
void count_literals(const std::uint8_t* in, std::size_t a, std::size_t b,
                    std::array<std::array<std::uint32_t, 256>, 4>& h) {
  std::size_t i = a;
  for (; i + 4 <= b; i += 4) {
    ++h[0][in[i]];
    ++h[1][in[i + 1]];
    ++h[2][in[i + 2]];
    ++h[3][in[i + 3]];
  }
  for (; i < b; ++i) ++h[0][in[i]];
}

/// Writes literals in[a, b), four codes per flush. `table` holds code | length << 16.
void put_literals(BitWriter& w, const std::uint8_t* in, std::size_t a, std::size_t b,
                  const std::array<std::uint32_t, kLitLenSymbols>& table) {
  std::size_t i = a;
  for (; i + 4 <= b; i += 4) {
    for (std::size_t k = 0; k < 4; ++k) {
      const std::uint32_t e = table[in[i + k]];
      w.put(e & 0xffff, e >> 16);
    }
    w.flush();
  }
  for (; i < b; ++i) {
    const std::uint32_t e = table[in[i]];
    w.put(e & 0xffff, e >> 16);
    w.flush();
  }
}

/// Writes the dynamic block header (RFC 1951 3.2.7) for the given code lengths.
void put_block_header(BitWriter& w, const std::array<std::uint8_t, kLitLenSymbols>& litlen,
                      const std::array<std::uint8_t, kDistanceSymbols>& dist) {
  int hlit = kLitLenSymbols;
  while (hlit > 257 && litlen[static_cast<std::size_t>(hlit - 1)] == 0) --hlit;
  int hdist = kDistanceSymbols;
  while (hdist > 1 && dist[static_cast<std::size_t>(hdist - 1)] == 0) --hdist;
  std::vector<std::uint8_t> all(litlen.begin(), litlen.begin() + hlit);
  all.insert(all.end(), dist.begin(), dist.begin() + hdist);

  // The lengths run-length coded: (symbol, extra bits value) pairs.
  std::vector<std::pair<std::uint8_t, std::uint8_t>> tokens;
  for (std::size_t i = 0; i < all.size();) {
    const std::uint8_t v = all[i];
    std::size_t run = 1;
    while (i + run < all.size() && all[i + run] == v) ++run;
    std::size_t left = run;
    if (v == 0) {
      while (left >= 11) {
        const std::size_t r = std::min<std::size_t>(left, 138);
        tokens.emplace_back(18, static_cast<std::uint8_t>(r - 11));
        left -= r;
      }
      if (left >= 3) {
        tokens.emplace_back(17, static_cast<std::uint8_t>(left - 3));
        left = 0;
      }
    } else if (left >= 4) {
      tokens.emplace_back(v, 0);
      --left;
      while (left >= 3) {
        const std::size_t r = std::min<std::size_t>(left, 6);
        tokens.emplace_back(16, static_cast<std::uint8_t>(r - 3));
        left -= r;
      }
    }
    for (; left > 0; --left) tokens.emplace_back(v, 0);
    i += run;
  }
  std::array<std::uint64_t, kCodeLengthSymbols> freq{};
  for (const auto& t : tokens) ++freq[t.first];
  if (std::count_if(freq.begin(), freq.end(), [](auto f) { return f > 0; }) < 2)
    ++freq[freq[0] == 0 ? 0 : 1];  // a Huffman code needs two symbols
  const auto cl_lengths = code_lengths(freq, kMaxCodeLengthBits);
  const auto cl_codes = canonical_codes(cl_lengths);

  static constexpr std::array<std::uint8_t, kCodeLengthSymbols> kOrder = {
      16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
  int hclen = kCodeLengthSymbols;
  while (hclen > 4 && cl_lengths[kOrder[static_cast<std::size_t>(hclen - 1)]] == 0) --hclen;

  w.put(1, 1);  // BFINAL
  w.put(2, 2);  // BTYPE: dynamic Huffman
  w.put(static_cast<unsigned>(hlit - 257), 5);
  w.put(static_cast<unsigned>(hdist - 1), 5);
  w.put(static_cast<unsigned>(hclen - 4), 4);
  w.flush();
  for (int i = 0; i < hclen; ++i) {
    w.put(cl_lengths[kOrder[static_cast<std::size_t>(i)]], 3);
    w.flush();
  }
  static constexpr std::array<std::uint8_t, 3> kExtraBits = {2, 3, 7};  // symbols 16, 17, 18
  for (const auto& [symbol, extra] : tokens) {
    w.put(cl_codes[symbol], cl_lengths[symbol]);
    if (symbol >= 16) w.put(extra, kExtraBits[symbol - 16u]);
    w.flush();
  }
}

}  // namespace

std::size_t bound(std::size_t n) {
  // Every literal costs at most kMaxLitLenBits, a match of at least 3 bytes at most
  // 12 + 5 + 15 + 13 = 45 bits: at most 15 bits a byte either way. 4 Adler-32 bytes and
  // 8 bytes of slack for the bit writer's whole-word stores.
  return kHeaderBound + (n * 15 + 7) / 8 + 4 + 8 + 8;
}

std::size_t compress(const std::uint8_t* in, std::size_t n, std::size_t pixel_bytes,
                     std::size_t row_bytes, std::uint8_t* out, Workspace& work) {
  std::vector<std::size_t> distances = {1};
  for (const std::size_t d : {pixel_bytes, row_bytes})
    if (d > distances.back() && d <= kMaxDistance) distances.push_back(d);
  find_runs(in, n, distances, work.runs);
  const auto& runs = work.runs;

  // Counts: literals between runs, the length and distance symbols of the runs' matches,
  // end of block.
  std::array<std::array<std::uint32_t, 256>, 4> hist{};
  std::array<std::uint64_t, kLitLenSymbols> freq{};
  std::array<std::uint64_t, kDistanceSymbols> dist_freq{};
  std::size_t at = 0;
  for (std::size_t r = 0; r < runs.size(); r += 3) {
    count_literals(in, at, runs[r], hist);
    const int dist_symbol = distance_code(distances[runs[r + 2]]).symbol;
    for_each_match(runs[r + 1], [&](unsigned len) {
      ++freq[static_cast<std::size_t>(length_code(len).symbol)];
      ++dist_freq[static_cast<std::size_t>(dist_symbol)];
    });
    at = std::size_t{runs[r]} + runs[r + 1];
  }
  count_literals(in, at, n, hist);
  for (std::size_t s = 0; s < 256; ++s) freq[s] = hist[0][s] + hist[1][s] + hist[2][s] + hist[3][s];
  freq[kEndOfBlock] = 1;
  if (std::count_if(freq.begin(), freq.end(), [](auto f) { return f > 0; }) < 2)
    freq[0] = 1;  // an empty input: a Huffman code needs two symbols
  // Two distance symbols at least, so that the distance code is complete (which every
  // inflater accepts) even with one distance used or none.
  for (std::size_t s = 0;
       std::count_if(dist_freq.begin(), dist_freq.end(), [](auto f) { return f > 0; }) < 2; ++s)
    dist_freq[s] += dist_freq[s] == 0 ? 1 : 0;

  const auto litlen = code_lengths(freq, kMaxLitLenBits);
  const auto codes = canonical_codes(litlen);
  const auto dist_lengths = code_lengths(dist_freq, kMaxDistanceBits);
  const auto dist_codes = canonical_codes(dist_lengths);
  std::array<std::uint32_t, kLitLenSymbols> table{};
  for (std::size_t s = 0; s < kLitLenSymbols; ++s)
    table[s] = codes[s] | static_cast<std::uint32_t>(litlen[s]) << 16;
  // A match of each length: length code and its extra bits; each distance: its code and
  // extra bits.
  std::array<std::uint32_t, kMaxMatch + 1> match_bits{};
  std::array<std::uint8_t, kMaxMatch + 1> match_count{};
  for (unsigned len = 3; len <= kMaxMatch; ++len) {
    const LengthCode c = length_code(len);
    const auto s = static_cast<std::size_t>(c.symbol);
    match_bits[len] = codes[s] | c.extra << litlen[s];
    match_count[len] = static_cast<std::uint8_t>(litlen[s] + c.extra_bits);
  }
  std::array<std::uint32_t, 3> dist_bits{};
  std::array<std::uint8_t, 3> dist_count{};
  for (std::size_t k = 0; k < distances.size(); ++k) {
    const LengthCode c = distance_code(distances[k]);
    const auto s = static_cast<std::size_t>(c.symbol);
    dist_bits[k] = dist_codes[s] | c.extra << dist_lengths[s];
    dist_count[k] = static_cast<std::uint8_t>(dist_lengths[s] + c.extra_bits);
  }

  out[0] = 0x78;  // CM 8, 32 KiB window
  out[1] = 0x01;  // FLEVEL 0 (fastest), FCHECK
  BitWriter w(out + 2);
  put_block_header(w, litlen, dist_lengths);
  at = 0;
  for (std::size_t r = 0; r < runs.size(); r += 3) {
    put_literals(w, in, at, runs[r], table);
    const std::size_t k = runs[r + 2];
    for_each_match(runs[r + 1], [&](unsigned len) {
      w.put(match_bits[len], match_count[len]);
      w.put(dist_bits[k], dist_count[k]);
      w.flush();
    });
    at = std::size_t{runs[r]} + runs[r + 1];
  }
  put_literals(w, in, at, n, table);
  w.put(table[kEndOfBlock] & 0xffff, table[kEndOfBlock] >> 16);
  std::uint8_t* end = w.finish();
  const std::uint32_t adler = libdeflate_adler32(1, in, n);
  for (int i = 0; i < 4; ++i) *end++ = static_cast<std::uint8_t>(adler >> (24 - 8 * i));
  return static_cast<std::size_t>(end - out);
}

}  // namespace shadepipe::fast_deflate
