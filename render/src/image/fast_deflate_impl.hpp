// The fast PNG level's compressor (image/fast_deflate.hpp), written once over a vector type V
// for the files that compile it for an instruction set: fast_deflate.cpp (SSE2, or plain bytes
// off x86) and fast_deflate_avx2.cpp (AVX2 with BMI2 and POPCNT). Everything here has internal
// linkage, so that the linker never takes one file's copy of a function, compiled for AVX2,
// for another's. Every instruction set writes the same bytes.
//
// Why our own compressor: on a GPU the draw of a typical scene takes a fraction of a
// millisecond and the PNG encode is the whole frame; libdeflate's fastest level spends most
// of its time in a hash-chain match search. On the filtered scanlines of a render what
// compresses is mostly zeros (a flat background, smooth shading under a good predictor) and
// residual pixels that repeat. So this encoder does a few cheap things and nothing else:
//
//  1. Filters each row with the predictor that leaves the most zero bytes: None, Sub, Up,
//     Average and Paeth are compared on an eighth of the row (16 bytes of every 128, a
//     register's worth of samples at a time), None winning ties, so that a black row
//     continues the zero run of the row before, filter-type byte included. (PngFilter::none,
//     up and paeth give every row that filter instead.)
//  2. Finds matches at two distances only, the byte and the pixel before, of at least
//     kMinRun bytes: 64-byte masks of the bytes equal to those d bytes earlier, whose runs of
//     16 set bits are found with four shifts. Runs of zeros are distance-1 matches; every
//     other byte is a literal.
//  3. Writes one dynamic-Huffman block per kBlockBytes of input, each with the code of its
//     own literal and match counts (a band of the image has its own statistics: the
//     background, the shading), literal/length codes of at most 12 bits, so that four
//     literals fit the 64-bit bit buffer between flushes. Most literals are the residuals 0,
//     +1 and -1: 64-byte masks of those three count them (one POPCNT each where the CPU has
//     it); the other values are counted one at a time.
//
// The output is an ordinary zlib stream that every inflater reads; BENCHMARKS.md (issue 17)
// has its speed and sizes against libdeflate and zlib.
//
// V (a struct of static functions) gives: kWidth (bytes per register; 0 for plain bytes, where
// only rgba_to_rgb is needed), Reg, load, store, zero, set1, samples (kWidth / 16 samples of
// 16 bytes, kChoiceStep apart), eq8, sub8, avg8 (rounding up), and_, or_, xor_, andnot
// (~a & b), unpacklo8 / unpackhi8 (bytes to 16-bit lanes; packs16 must undo their lane order),
// sub16, add16, max16, cmpgt16, packs16, movemask8 (a bit per byte), sum_bytes, and
// rgba_to_rgb (a row's alpha bytes dropped).
#pragma once

#include "image/fast_deflate.hpp"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace shadepipe::fast_deflate {
namespace {  // one copy per file that includes this: see above

constexpr std::size_t kMinRun = 16;  // shorter matches cost about what their literals do
constexpr std::size_t kMaxMatch = 258;

/// Bytes from one 16-byte sample of a row to the next in best_filter(): an eighth of the row
/// decides its filter (a quarter: S1's file 0.06% smaller, its encode 3.6% slower; the whole
/// row: another 10% slower, 0.1% smaller).
constexpr std::size_t kChoiceStep = 128;

enum Type : std::uint8_t { kNone = 0, kSub = 1, kUp = 2, kAverage = 3, kPaeth = 4 };
constexpr int kTypes = 5;

/// Paeth's predictor (PNG 9.4): a the byte to the left, b above, d above-left.
inline int paeth(int a, int b, int d) {
  const int pa = std::abs(b - d), pb = std::abs(a - d), pc = std::abs(a + b - 2 * d);
  return (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : d);
}

/// The predictor of filter `type` for one byte.
inline int predict(int type, int a, int b, int d) {
  switch (type) {
    case kNone:
      return 0;
    case kSub:
      return a;
    case kUp:
      return b;
    case kAverage:
      return (a + b) >> 1;
    default:
      return paeth(a, b, d);
  }
}

/// Filters bytes [from, to) of a row one at a time (cur the row, prev the row above).
inline void filter_bytes(int type, const std::uint8_t* cur, const std::uint8_t* prev,
                         std::size_t from, std::size_t to, std::size_t bpp, std::uint8_t* out) {
  for (std::size_t i = from; i < to; ++i) {
    const int a = i >= bpp ? cur[i - bpp] : 0;
    const int d = i >= bpp ? prev[i - bpp] : 0;
    out[i] = static_cast<std::uint8_t>(cur[i] - predict(type, a, prev[i], d));
  }
}

/// floor((a + b) / 2) of each byte (avg8 rounds up).
template <class V>
typename V::Reg average_v(typename V::Reg a, typename V::Reg b) {
  return V::sub8(V::avg8(a, b), V::and_(V::xor_(a, b), V::set1(1)));
}

/// Paeth's predictor of each byte: the distances in 16-bit lanes, the choice as byte masks.
template <class V>
[[gnu::always_inline]] inline typename V::Reg paeth_v(typename V::Reg a, typename V::Reg b,
                                                      typename V::Reg d) {
  using Reg = typename V::Reg;
  const Reg z = V::zero();
  Reg not_a[2], not_b[2];
  for (int half = 0; half < 2; ++half) {
    const Reg a16 = half == 0 ? V::unpacklo8(a, z) : V::unpackhi8(a, z);
    const Reg b16 = half == 0 ? V::unpacklo8(b, z) : V::unpackhi8(b, z);
    const Reg d16 = half == 0 ? V::unpacklo8(d, z) : V::unpackhi8(d, z);
    const Reg bd = V::sub16(b16, d16), ad = V::sub16(a16, d16), sum = V::add16(bd, ad);
    const Reg pa = V::max16(bd, V::sub16(z, bd)), pb = V::max16(ad, V::sub16(z, ad));
    const Reg pc = V::max16(sum, V::sub16(z, sum));
    not_a[half] = V::or_(V::cmpgt16(pa, pb), V::cmpgt16(pa, pc));
    not_b[half] = V::cmpgt16(pb, pc);
  }
  const Reg na = V::packs16(not_a[0], not_a[1]);
  const Reg nb = V::packs16(not_b[0], not_b[1]);
  const Reg b_or_d = V::or_(V::andnot(nb, b), V::and_(nb, d));
  return V::or_(V::andnot(na, a), V::and_(na, b_or_d));
}

template <class V, int T>
typename V::Reg predict_v(typename V::Reg a, typename V::Reg b, typename V::Reg d) {
  if constexpr (T == kSub) return a;
  if constexpr (T == kUp) return b;
  if constexpr (T == kAverage) return average_v<V>(a, b);
  if constexpr (T == kPaeth) return paeth_v<V>(a, b, d);
  return V::zero();
}

/// Filters bytes [bpp, n) of a row kWidth at a time; returns where the byte-wise tail starts.
template <class V, int T>
std::size_t filter_v(const std::uint8_t* cur, const std::uint8_t* prev, std::size_t n,
                     std::size_t bpp, std::uint8_t* out) {
  std::size_t i = bpp;
  for (; i + V::kWidth <= n; i += V::kWidth)
    V::store(out + i,
             V::sub8(V::load(cur + i), predict_v<V, T>(V::load(cur + i - bpp), V::load(prev + i),
                                                       V::load(prev + i - bpp))));
  return i;
}

/// Filters a row of n bytes (cur; prev the row above, zeros for the first) into out.
template <class V>
void filter_row(int type, const std::uint8_t* cur, const std::uint8_t* prev, std::size_t n,
                std::size_t bpp, std::uint8_t* out) {
  if (type == kNone) {
    std::memcpy(out, cur, n);
    return;
  }
  std::size_t i = std::min(bpp, n);
  filter_bytes(type, cur, prev, 0, i, bpp, out);
  if constexpr (V::kWidth > 0) {
    switch (type) {
      case kSub:
        i = filter_v<V, kSub>(cur, prev, n, bpp, out);
        break;
      case kUp:
        i = filter_v<V, kUp>(cur, prev, n, bpp, out);
        break;
      case kAverage:
        i = filter_v<V, kAverage>(cur, prev, n, bpp, out);
        break;
      default:
        i = filter_v<V, kPaeth>(cur, prev, n, bpp, out);
        break;
    }
    i = std::max(i, std::min(bpp, n));
  }
  filter_bytes(type, cur, prev, i, n, bpp, out);
}

/// The filter type that leaves the most zero bytes in the samples of the row (16 bytes every
/// kChoiceStep from byte bpp; every byte of a row too short for one), the lowest type of a tie.
/// Each register takes kWidth / 16 samples; the samples no register takes are counted byte by
/// byte, so every instruction set counts the same bytes.
template <class V>
int best_filter(const std::uint8_t* cur, const std::uint8_t* prev, std::size_t n, std::size_t bpp) {
  std::array<std::size_t, kTypes> zeros{};
  auto count_bytes = [&](std::size_t from, std::size_t to) {
    for (std::size_t i = from; i < to; ++i) {
      const int a = i >= bpp ? cur[i - bpp] : 0;
      const int d = i >= bpp ? prev[i - bpp] : 0;
      for (int t = 0; t < kTypes; ++t)
        zeros[static_cast<std::size_t>(t)] += cur[i] == (predict(t, a, prev[i], d) & 0xff);
    }
  };
  std::size_t i = std::min(bpp, n);
  count_bytes(0, i);
  if (i + 16 > n) {  // too short for a sample: every byte
    count_bytes(i, n);
    i = n;
  }
  if constexpr (V::kWidth > 0) {
    using Reg = typename V::Reg;
    constexpr std::size_t kSamples = V::kWidth / 16;
    constexpr std::size_t kSpan = (kSamples - 1) * kChoiceStep + 16;  // what one register reads
    const Reg z = V::zero();
    while (i + kSpan <= n) {
      // Byte counters (minus the 0xff of each equal byte), summed before 255 steps.
      Reg acc[kTypes] = {z, z, z, z, z};
      const std::size_t stop = std::min(n, i + 255 * kSamples * kChoiceStep);
      for (; i + kSpan <= stop; i += kSamples * kChoiceStep) {
        const Reg c = V::samples(cur + i), a = V::samples(cur + i - bpp);
        const Reg b = V::samples(prev + i), d = V::samples(prev + i - bpp);
        acc[kNone] = V::sub8(acc[kNone], V::eq8(c, z));
        acc[kSub] = V::sub8(acc[kSub], V::eq8(c, a));
        acc[kUp] = V::sub8(acc[kUp], V::eq8(c, b));
        acc[kAverage] = V::sub8(acc[kAverage], V::eq8(c, average_v<V>(a, b)));
        acc[kPaeth] = V::sub8(acc[kPaeth], V::eq8(c, paeth_v<V>(a, b, d)));
      }
      for (int t = 0; t < kTypes; ++t) zeros[static_cast<std::size_t>(t)] += V::sum_bytes(acc[t]);
    }
  }
  for (; i + 16 <= n; i += kChoiceStep) count_bytes(i, i + 16);
  int best = kNone;
  for (int t = 1; t < kTypes; ++t)
    if (zeros[static_cast<std::size_t>(t)] > zeros[static_cast<std::size_t>(best)]) best = t;
  return best;
}

/// Drops the alpha bytes of pixels [from, pixels). Each pixel but the last is one 4-byte copy
/// whose fourth byte the next pixel overwrites, so the loop never writes past the row.
inline void rgba_to_rgb_bytes(const std::uint8_t* src, std::size_t from, std::size_t pixels,
                              std::uint8_t* dst) {
  for (std::size_t i = from; i + 1 < pixels; ++i) std::memcpy(dst + 3 * i, src + 4 * i, 4);
  if (from < pixels) std::memcpy(dst + 3 * (pixels - 1), src + 4 * (pixels - 1), 3);
}

/// Bit i set when in[i] == in[i - d], for i in 0..63 (in - d must be readable).
template <class V>
std::uint64_t equal_mask64(const std::uint8_t* in, std::size_t d) {
  std::uint64_t m = 0;
  if constexpr (V::kWidth == 0) {
    const std::uint8_t* before = in - d;
    for (unsigned i = 0; i < 64; ++i) m |= static_cast<std::uint64_t>(in[i] == before[i]) << i;
  } else {
    for (std::size_t k = 0; k < 64; k += V::kWidth)
      m |= std::uint64_t{V::movemask8(V::eq8(V::load(in + k), V::load(in + k - d)))} << k;
  }
  return m;
}

/// Bit j set where the 64-bit mask has kMinRun set bits from j on.
inline std::uint64_t run_starts(std::uint64_t m) {
  static_assert(kMinRun == 16, "four shifts find runs of sixteen");
  m &= m >> 1;
  m &= m >> 2;
  m &= m >> 4;
  return m & (m >> 8);
}

/// Kernels::find_matches: at each window of 64 bytes the equal-byte masks of each distance,
/// whose runs of kMinRun set bits start matches; the earliest start wins, the longest of those
/// starting there.
template <class V>
void find_matches(const std::uint8_t* in, std::size_t n, const std::vector<std::size_t>& distances,
                  std::vector<std::uint32_t>& runs) {
  constexpr std::size_t kStep = 64 - kMinRun;  // the starts a 64-byte mask decides
  constexpr std::uint64_t kStarts = (std::uint64_t{1} << kStep) - 1;
  runs.clear();
  std::size_t i = 0;
  while (i < n) {
    std::uint64_t starts[3] = {0, 0, 0};
    std::uint64_t any = 0;
    for (std::size_t k = 0; k < distances.size(); ++k) {
      if (distances[k] > i) break;  // ascending: the rest reach before the input too
      starts[k] = run_starts(equal_mask64<V>(in + i, distances[k])) & kStarts;
      any |= starts[k];
    }
    if (any == 0) {
      i += kStep;
      continue;
    }
    const auto first = static_cast<std::size_t>(std::countr_zero(any));
    const std::size_t start = i + first;
    if (start + 3 > n) break;  // the rest are literals
    std::size_t best_end = 0, best = 0;
    for (std::size_t k = 0; k < distances.size(); ++k) {
      if ((starts[k] >> first & 1) == 0) continue;
      std::size_t end = start + kMinRun;
      while (end < n) {
        const std::uint64_t differ = ~equal_mask64<V>(in + end, distances[k]);
        if (differ != 0) {
          end += static_cast<std::size_t>(std::countr_zero(differ));
          break;
        }
        end += 64;
      }
      end = std::min(end, n);
      if (end > best_end) {
        best_end = end;
        best = k;
      }
      if (end - start >= kMaxMatch) break;  // long enough: a flat area, read once
    }
    runs.push_back(static_cast<std::uint32_t>(start));
    runs.push_back(static_cast<std::uint32_t>(best_end - start));
    runs.push_back(static_cast<std::uint32_t>(best));
    i = best_end;
  }
}

constexpr int kLitLenSymbols = 286;  // 0..255 literals, 256 end of block, 257..285 lengths
constexpr int kEndOfBlock = 256;
constexpr int kMaxLitLenBits = 12;  // four codes + 7 pending bits fit 55 of 64 bits
constexpr int kDistanceSymbols = 30;
constexpr int kMaxDistanceBits = 15;
constexpr int kCodeLengthSymbols = 19;
constexpr int kMaxCodeLengthBits = 7;
/// Input bytes per block (each with its own Huffman code, from its own counts): the image
/// in bands, each coded for its own content, at the cost of a block header (about 100
/// bytes) and a code each.
constexpr std::size_t kBlockBytes = std::size_t{1} << 16;
constexpr std::size_t kHeaderBound = 2 + 320;  // zlib header; block header at most ~300 bytes

/// Little-endian 64-bit store: byte i of the output is bits 8i..8i+7 on every host.
inline void store_le(std::uint8_t* p, std::uint64_t w) {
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
    buffer_ >>= pending_ & ~7u;  // at most 56: pending_ stays below 64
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
    // The used symbols sorted by count, then symbol: one integer key each (counts are
    // below 2^32, symbols below 2^9), so that the sort compares integers.
    std::array<std::uint64_t, N> keys;
    std::size_t m = 0;
    for (std::size_t s = 0; s < N; ++s)
      if (freq[s] > 0) keys[m++] = freq[s] << 9 | s;
    std::sort(keys.begin(), keys.begin() + static_cast<std::ptrdiff_t>(m));
    std::array<int, N> leaves;
    // Nodes 0..m-1 are the sorted leaves, m..2m-2 the internal nodes in creation order
    // (their weights never decrease, so they form the second queue).
    std::array<std::uint64_t, 2 * N> weight;
    std::array<int, 2 * N> parent;
    for (std::size_t i = 0; i < m; ++i) {
      leaves[i] = static_cast<int>(keys[i] & 511);
      weight[i] = keys[i] >> 9;
    }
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
    std::array<int, 2 * N> depth;
    depth[2 * m - 2] = 0;  // the root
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

inline LengthCode length_code(unsigned length) {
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
inline LengthCode distance_code(std::size_t distance) {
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

/// Four literal codes of in[0..4) joined as a tree (two pairs, then the pairs), so that
/// the shifts do not wait on one another: the bits, and their count (at most 48) in `count`.
[[gnu::always_inline]] inline std::uint64_t join4(
    const std::uint8_t* in, const std::array<std::uint32_t, kLitLenSymbols>& table,
    unsigned& count) {
  const std::uint32_t e0 = table[in[0]], e1 = table[in[1]];
  const std::uint32_t e2 = table[in[2]], e3 = table[in[3]];
  const unsigned l0 = e0 >> 16, l1 = e1 >> 16, l2 = e2 >> 16, l3 = e3 >> 16;
  const std::uint64_t p01 = (e0 & 0xffff) | std::uint64_t{e1 & 0xffff} << l0;
  const std::uint64_t p23 = (e2 & 0xffff) | std::uint64_t{e3 & 0xffff} << l2;
  count = l0 + l1 + l2 + l3;
  return p01 | p23 << (l0 + l1);
}

/// Where the 64 bytes from p hold the residuals a render's literals mostly are: 0, +1 and -1
/// (66%, 19% and 10% of S1's literals), and every other value: a bit per byte (for the counts).
struct Classes {
  std::uint64_t zero, one, minus_one, other;
};

template <class V>
[[gnu::always_inline]] inline Classes classes64(const std::uint8_t* p) {
  Classes c{0, 0, 0, 0};
  if constexpr (V::kWidth == 0) {
    for (unsigned i = 0; i < 64; ++i) {
      c.zero |= std::uint64_t{p[i] == 0} << i;
      c.one |= std::uint64_t{p[i] == 1} << i;
      c.minus_one |= std::uint64_t{p[i] == 255} << i;
    }
  } else {
    const typename V::Reg zero = V::zero(), one = V::set1(1), minus_one = V::set1(-1);
    for (std::size_t k = 0; k < 64; k += V::kWidth) {
      const typename V::Reg v = V::load(p + k);
      c.zero |= std::uint64_t{V::movemask8(V::eq8(v, zero))} << k;
      c.one |= std::uint64_t{V::movemask8(V::eq8(v, one))} << k;
      c.minus_one |= std::uint64_t{V::movemask8(V::eq8(v, minus_one))} << k;
    }
  }
  c.other = ~(c.zero | c.one | c.minus_one);
  return c;
}

/// Writes literals in[a, b): eight codes per flush where they fit the 56 bits a flush leaves
/// room for (the short codes of a render's residuals nearly always do), else four. `table`
/// holds code | length << 16. (Four literals of 0, +1 and -1 looked up at once from their
/// classes64 masks were tried: no faster.)
void put_literals(BitWriter& w, const std::uint8_t* in, std::size_t a, std::size_t b,
                  const std::array<std::uint32_t, kLitLenSymbols>& table) {
  std::size_t i = a;
  for (; i + 8 <= b; i += 8) {
    unsigned n0 = 0, n1 = 0;
    const std::uint64_t q0 = join4(in + i, table, n0);
    const std::uint64_t q1 = join4(in + i + 4, table, n1);
    if (n0 + n1 <= 56) {
      w.put(q0 | q1 << n0, n0 + n1);
    } else {
      w.put(q0, n0);
      w.flush();
      w.put(q1, n1);
    }
    w.flush();
  }
  if (i + 4 <= b) {
    unsigned n = 0;
    const std::uint64_t q = join4(in + i, table, n);
    w.put(q, n);
    w.flush();
    i += 4;
  }
  for (; i < b; ++i) {  // at most three: 36 bits
    const std::uint32_t e = table[in[i]];
    w.put(e & 0xffff, e >> 16);
  }
  w.flush();
}

/// Writes the dynamic block header (RFC 1951 3.2.7) for the given code lengths.
inline void put_block_header(BitWriter& w, bool final,
                             const std::array<std::uint8_t, kLitLenSymbols>& litlen,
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

  w.put(final ? 1 : 0, 1);  // BFINAL
  w.put(2, 2);              // BTYPE: dynamic Huffman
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

// ---- Deflate ----

/// Bytes past the input that the match search reads.
constexpr std::size_t kSlack = 80;

/// Zeros the kSlack bytes past in[0, n), so that what the search reads there is the same
/// for every call (it never lets a match reach into them).
inline void set_slack(std::uint8_t* in, std::size_t n) {
  std::memset(in + n, 0, kSlack);
}

/// Adds the literals in[a, b) (in has kSlack readable bytes past b) to `counts`: the 0s, 1s and
/// 255s of each 64 bytes from their masks (classes64), the other values one at a time.
template <class V>
void count_literals(const std::uint8_t* in, std::size_t a, std::size_t b,
                    std::array<std::uint64_t, kLitLenSymbols>& counts) {
  for (std::size_t i = a; i < b; i += 64) {
    const Classes c = classes64<V>(in + i);
    const std::uint64_t keep = b - i >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << (b - i)) - 1;
    counts[0] += static_cast<unsigned>(std::popcount(c.zero & keep));
    counts[1] += static_cast<unsigned>(std::popcount(c.one & keep));
    counts[255] += static_cast<unsigned>(std::popcount(c.minus_one & keep));
    for (std::uint64_t o = c.other & keep; o != 0; o &= o - 1)
      ++counts[in[i + static_cast<std::size_t>(std::countr_zero(o))]];
  }
}

/// Compresses in[0, n) (kSlack readable bytes past n) as raw deflate blocks into out, with
/// matches at the given distances, none reaching before in; returns the bytes written. The
/// last block is final when `last`; else an empty stored block follows it (a sync flush), so
/// that the output ends on a byte and another segment's blocks can follow.
template <class V>
std::size_t deflate_segment(const std::uint8_t* in, std::size_t n,
                            const std::vector<std::size_t>& distances, bool last, std::uint8_t* out,
                            std::vector<std::uint32_t>& runs) {
  find_matches<V>(in, n, distances, runs);
  std::array<std::size_t, 3> dist_symbol{};
  for (std::size_t k = 0; k < distances.size(); ++k)
    dist_symbol[k] = static_cast<std::size_t>(distance_code(distances[k]).symbol);

  BitWriter w(out);
  // One block per kBlockBytes of input or so, each ending where a match ends.
  std::size_t at = 0, r = 0;
  do {
    const std::size_t target = std::min(n, at + kBlockBytes);
    std::size_t r_end = r;
    while (r_end < runs.size() && runs[r_end] < target) r_end += 3;
    const std::size_t block_end =
        r_end > r ? std::max<std::size_t>(target, std::size_t{runs[r_end - 3]} + runs[r_end - 2])
                  : target;

    // Counts: literals between runs, the length and distance symbols of the runs' matches,
    // end of block.
    std::array<std::uint64_t, kLitLenSymbols> freq{};
    std::array<std::uint64_t, kDistanceSymbols> dist_freq{};
    std::size_t lit = at;
    for (std::size_t q = r; q < r_end; q += 3) {
      count_literals<V>(in, lit, runs[q], freq);
      for_each_match(runs[q + 1], [&](unsigned len) {
        ++freq[static_cast<std::size_t>(length_code(len).symbol)];
        ++dist_freq[dist_symbol[runs[q + 2]]];
      });
      lit = std::size_t{runs[q]} + runs[q + 1];
    }
    count_literals<V>(in, lit, block_end, freq);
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
    // Each distance: its code and extra bits.
    std::array<std::uint32_t, 3> dist_bits{};
    std::array<std::uint8_t, 3> dist_count{};
    for (std::size_t k = 0; k < distances.size(); ++k) {
      const LengthCode c = distance_code(distances[k]);
      const auto s = static_cast<std::size_t>(c.symbol);
      dist_bits[k] = dist_codes[s] | c.extra << dist_lengths[s];
      dist_count[k] = static_cast<std::uint8_t>(dist_lengths[s] + c.extra_bits);
    }

    put_block_header(w, last && block_end == n, litlen, dist_lengths);
    lit = at;
    for (std::size_t q = r; q < r_end; q += 3) {
      put_literals(w, in, lit, runs[q], table);
      const std::size_t k = runs[q + 2];
      for_each_match(runs[q + 1], [&](unsigned len) {
        const LengthCode c = length_code(len);
        const auto s = static_cast<std::size_t>(c.symbol);
        w.put(codes[s] | c.extra << litlen[s], litlen[s] + c.extra_bits);
        w.put(dist_bits[k], dist_count[k]);
        w.flush();
      });
      lit = std::size_t{runs[q]} + runs[q + 1];
    }
    put_literals(w, in, lit, block_end, table);
    w.put(table[kEndOfBlock] & 0xffff, table[kEndOfBlock] >> 16);
    w.flush();
    at = block_end;
    r = r_end;
  } while (at < n);
  if (!last) w.put(0, 3);  // BFINAL 0, BTYPE 00: a stored block
  std::uint8_t* end = w.finish();
  if (!last)  // its LEN 0 and NLEN
    for (const std::uint8_t b : {0x00, 0x00, 0xff, 0xff}) *end++ = b;
  return static_cast<std::size_t>(end - out);
}

/// Writes the zlib header (RFC 1950) the fast level's streams start with.
inline void put_zlib_header(std::uint8_t* out) {
  out[0] = 0x78;  // CM 8, 32 KiB window
  out[1] = 0x01;  // FLEVEL 0 (fastest), FCHECK
}

/// Writes a stream's Adler-32 (big-endian) at out; returns the end.
inline std::uint8_t* put_adler(std::uint8_t* out, std::uint32_t adler) {
  for (int i = 0; i < 4; ++i) *out++ = static_cast<std::uint8_t>(adler >> (24 - 8 * i));
  return out;
}

/// The match distances for pixels of `bpp` bytes: the byte and the pixel before. (The row
/// above, too, was tried: a greedy choice of the earliest match then takes row matches
/// whose long distance code costs more than the zero runs they displace; S2 grew by 5%.)
inline std::vector<std::size_t> match_distances(std::size_t bpp) {
  std::vector<std::size_t> distances = {1};
  if (bpp > 1) distances.push_back(bpp);
  return distances;
}

/// Kernels::compress_rows for instruction set V.
template <class V>
Segment compress_rows_v(const std::uint8_t* rgba, std::size_t width, std::size_t y0, std::size_t y1,
                        std::size_t bpp, RowFilter filter, bool last, std::uint8_t* out,
                        Workspace& work) {
  const std::size_t row_bytes = width * bpp, stride = row_bytes + 1, n = stride * (y1 - y0);
  if (work.filtered.size() < n + kSlack) work.filtered.resize(n + kSlack);
  if (work.rows.size() < 3 * row_bytes) work.rows.resize(3 * row_bytes);
  std::uint8_t* filtered = work.filtered.data();
  const auto source = [&](std::size_t y) {
    const std::uint8_t* row = rgba + y * width * 4;
    if (bpp == 4) return row;
    std::uint8_t* rgb = work.rows.data() + (1 + y % 2) * row_bytes;
    V::rgba_to_rgb(row, width, rgb);
    return const_cast<const std::uint8_t*>(rgb);
  };
  std::memset(work.rows.data(), 0, row_bytes);  // the row above the first
  const std::uint8_t* prev = y0 > 0 ? source(y0 - 1) : work.rows.data();
  for (std::size_t y = y0; y < y1; ++y) {
    const std::uint8_t* cur = source(y);
    int type = kNone;
    switch (filter) {
      case RowFilter::none:
        break;
      case RowFilter::up:
        type = kUp;
        break;
      case RowFilter::paeth:
        type = kPaeth;
        break;
      case RowFilter::choose:
        type = best_filter<V>(cur, prev, row_bytes, bpp);
        break;
    }
    std::uint8_t* row = filtered + (y - y0) * stride;
    row[0] = static_cast<std::uint8_t>(type);
    filter_row<V>(type, cur, prev, row_bytes, bpp, row + 1);
    prev = cur;
  }
  set_slack(filtered, n);
  return {deflate_segment<V>(filtered, n, match_distances(bpp), last, out, work.runs),
          libdeflate_adler32(1, filtered, n)};
}

/// Kernels::compress for instruction set V.
template <class V>
std::size_t compress_v(const std::uint8_t* in, std::size_t n, std::size_t pixel_bytes,
                       std::uint8_t* out, Workspace& work) {
  if (work.filtered.size() < n + kSlack) work.filtered.resize(n + kSlack);
  if (n > 0) std::memcpy(work.filtered.data(), in, n);
  set_slack(work.filtered.data(), n);
  put_zlib_header(out);
  const std::size_t bytes = deflate_segment<V>(
      work.filtered.data(), n, match_distances(pixel_bytes), true, out + 2, work.runs);
  const std::uint8_t* end =
      put_adler(out + 2 + bytes, libdeflate_adler32(1, work.filtered.data(), n));
  return static_cast<std::size_t>(end - out);
}

/// The kernels of instruction set V.
template <class V>
Kernels make_kernels(const char* name) {
  return {name, &compress_rows_v<V>, &compress_v<V>};
}

}  // namespace
}  // namespace shadepipe::fast_deflate
