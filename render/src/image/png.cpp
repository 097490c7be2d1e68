// PNG writer and reader.
//
// Why our own writer: every render ends in a PNG encode, and libpng's writer (zlib, one
// filter choice per row through callbacks) costs several times what the render itself does
// on small scenes. The format needed here is tiny: signature, IHDR, one IDAT holding the
// filtered scanlines compressed as one zlib stream, IEND. The stream comes from our own
// filter and deflate at the fast level, the default (image/fast_deflate.cpp: a per-row filter
// choice, matches at two distances, a Huffman code per band of rows), or from libdeflate at a
// level. For the libdeflate levels the scanlines
// are filtered into one buffer (no per-row allocations), the filters work on eight bytes at a time
// without data-dependent branches, and the output vector is allocated once at its exact size. Fresh
// multi-megabyte buffers cost about as much in page faults as the compression itself, so PngEncoder
// keeps its buffers and compressor between calls; encode_png is a one-shot PngEncoder.
//
// Reading is rare (tests, compare baselines, glTF textures) and has to accept every PNG
// variant, so it goes through libpng's simplified API, which also turns its longjmp-based
// errors into return codes.
#include <shadepipe/png.hpp>

#include "image/fast_deflate.hpp"

#include <libdeflate.h>
#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <thread>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace shadepipe {
namespace {

constexpr std::array<std::uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

/// Largest chunk length the format allows (2^31 - 1).
constexpr std::size_t kMaxChunk = 0x7fffffff;

/// PNG filter type bytes.
enum FilterType : std::uint8_t { kNone = 0, kSub = 1, kUp = 2, kAverage = 3, kPaeth = 4 };

void put_u32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

/// Writes the 8 bytes of a chunk header (length, type) at p.
void put_chunk_header(std::uint8_t* p, std::size_t length, const char (&type)[5]) {
  put_u32(p, static_cast<std::uint32_t>(length));
  std::memcpy(p + 4, type, 4);
}

/// Writes the CRC of the chunk whose header starts at p and whose data is `length` bytes.
void put_chunk_crc(std::uint8_t* p, std::size_t length) {
  put_u32(p + 8 + length, libdeflate_crc32(0, p + 4, length + 4));
}

/// Appends a whole chunk (header, data, CRC) to out.
void append_chunk(std::vector<std::uint8_t>& out, const char (&type)[5], const std::uint8_t* data,
                  std::size_t length) {
  const std::size_t at = out.size();
  out.resize(at + 12 + length);
  put_chunk_header(out.data() + at, length, type);
  if (length > 0) std::memcpy(out.data() + at + 8, data, length);
  put_chunk_crc(out.data() + at, length);
}

// Eight bytes at a time in a 64-bit word (SWAR): portable, and fast at -O2, where GCC does
// not vectorise loops whose pointers might alias. Byte lanes never interact, so the results
// do not depend on endianness.
using Word = std::uint64_t;
constexpr Word kHigh = 0x8080808080808080ull;
constexpr Word kLow7 = 0x7f7f7f7f7f7f7f7full;

Word load(const std::uint8_t* p) {
  Word w = 0;
  std::memcpy(&w, p, sizeof w);
  return w;
}

void store(std::uint8_t* p, Word w) {
  std::memcpy(p, &w, sizeof w);
}

/// Byte-wise a - b modulo 256 (no borrow crosses a byte).
Word sub_bytes(Word a, Word b) {
  return ((a | kHigh) - (b & ~kHigh)) ^ ((a ^ ~b) & kHigh);
}

/// Byte-wise floor((a + b) / 2).
Word avg_bytes(Word a, Word b) {
  return (a & b) + (((a ^ b) >> 1) & kLow7);
}

/// True when every alpha byte is 255: ANDs two pixels at a time, no branch per pixel.
bool all_opaque(const std::uint8_t* rgba, std::size_t pixels) {
  static constexpr std::uint8_t kAlphaBytes[8] = {0, 0, 0, 0xff, 0, 0, 0, 0xff};
  const Word alpha = load(kAlphaBytes);
  const std::size_t words = pixels / 2;
  constexpr std::size_t kBlock = 2048;  // words per early-out check
  std::size_t start = 0;
#if defined(__SSE2__)
  // 64 bytes per step into four accumulators (the scalar loop below takes 8: 5% of a fast
  // encode).
  const __m128i alpha128 = _mm_set1_epi32(static_cast<int>(0xff000000u));
  for (; start + kBlock <= words; start += kBlock) {
    __m128i acc[4];
    for (auto& a : acc) a = _mm_set1_epi8(-1);
    for (std::size_t i = start; i < start + kBlock; i += 8)
      for (std::size_t k = 0; k < 4; ++k)
        acc[k] = _mm_and_si128(
            acc[k], _mm_loadu_si128(reinterpret_cast<const __m128i*>(rgba + 8 * i + 16 * k)));
    const __m128i all = _mm_and_si128(_mm_and_si128(acc[0], acc[1]), _mm_and_si128(acc[2], acc[3]));
    if (_mm_movemask_epi8(_mm_cmpeq_epi32(_mm_and_si128(all, alpha128), alpha128)) != 0xffff)
      return false;
  }
#endif
  for (; start < words; start += kBlock) {
    const std::size_t end = std::min(words, start + kBlock);
    Word acc = ~Word{0};
    for (std::size_t i = start; i < end; ++i) acc &= load(rgba + 8 * i);
    if ((acc & alpha) != alpha) return false;
  }
  return pixels % 2 == 0 || rgba[4 * pixels - 1] == 0xff;
}

void filter_sub(const std::uint8_t* cur, std::size_t n, std::size_t bpp, std::uint8_t* out) {
  std::size_t i = 0;
  for (; i < bpp && i < n; ++i) out[i] = cur[i];
  for (; i + 8 <= n; i += 8) store(out + i, sub_bytes(load(cur + i), load(cur + i - bpp)));
  for (; i < n; ++i) out[i] = static_cast<std::uint8_t>(cur[i] - cur[i - bpp]);
}

void filter_up(const std::uint8_t* cur, const std::uint8_t* prev, std::size_t n,
               std::uint8_t* out) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) store(out + i, sub_bytes(load(cur + i), load(prev + i)));
  for (; i < n; ++i) out[i] = static_cast<std::uint8_t>(cur[i] - prev[i]);
}

void filter_average(const std::uint8_t* cur, const std::uint8_t* prev, std::size_t n,
                    std::size_t bpp, std::uint8_t* out) {
  std::size_t i = 0;
  for (; i < bpp && i < n; ++i) out[i] = static_cast<std::uint8_t>(cur[i] - (prev[i] >> 1));
  for (; i + 8 <= n; i += 8)
    store(out + i, sub_bytes(load(cur + i), avg_bytes(load(cur + i - bpp), load(prev + i))));
  for (; i < n; ++i) out[i] = static_cast<std::uint8_t>(cur[i] - ((cur[i - bpp] + prev[i]) >> 1));
}

void filter_paeth(const std::uint8_t* cur, const std::uint8_t* prev, std::size_t n, std::size_t bpp,
                  std::uint8_t* out) {
  // For the first pixel left and upper-left are 0, so the predictor is the byte above.
  for (std::size_t i = 0; i < bpp; ++i) out[i] = static_cast<std::uint8_t>(cur[i] - prev[i]);
  for (std::size_t i = bpp; i < n; ++i) {
    const int a = cur[i - bpp];
    const int b = prev[i];
    const int c = prev[i - bpp];
    const int pa = std::abs(b - c);
    const int pb = std::abs(a - c);
    const int pc = std::abs(a + b - 2 * c);
    const int pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
    out[i] = static_cast<std::uint8_t>(cur[i] - pred);
  }
}

/// libpng's heuristic: the sum of the filtered bytes read as signed magnitudes.
std::uint64_t signed_abs_sum(const std::uint8_t* p, std::size_t n) {
  constexpr Word kOnes = 0x0101010101010101ull;
  constexpr Word kEvenBytes = 0x00ff00ff00ff00ffull;
  std::uint64_t sum = 0;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const Word w = load(p + i);
    const Word negative = ((w & kHigh) >> 7) * 0xff;             // 0xff in each byte >= 128
    const Word magnitude = (w ^ negative) + (negative & kOnes);  // 256 - x there; no carry
    const Word pairs = (magnitude & kEvenBytes) + ((magnitude >> 8) & kEvenBytes);
    sum += (pairs * 0x0001000100010001ull) >> 48;  // the four 16-bit lanes, at most 1024
  }
  for (; i < n; ++i) sum += static_cast<std::uint32_t>(std::abs(static_cast<std::int8_t>(p[i])));
  return sum;
}

/// Filters one scanline into out (the filter-type byte first, then n bytes).
/// `scratch` holds 4 * n bytes for the adaptive candidates.
void filter_row(PngFilter filter, const std::uint8_t* cur, const std::uint8_t* prev, std::size_t n,
                std::size_t bpp, std::uint8_t* out, std::uint8_t* scratch) {
  switch (filter) {
    case PngFilter::none:
      out[0] = kNone;
      std::memcpy(out + 1, cur, n);
      return;
    case PngFilter::up:
    case PngFilter::automatic:  // resolved by PngEncoder::encode: up at these levels
      out[0] = kUp;
      filter_up(cur, prev, n, out + 1);
      return;
    case PngFilter::paeth:
      out[0] = kPaeth;
      filter_paeth(cur, prev, n, bpp, out + 1);
      return;
    case PngFilter::adaptive: {
      const std::uint8_t* cand[5] = {cur, scratch, scratch + n, scratch + 2 * n, scratch + 3 * n};
      filter_sub(cur, n, bpp, scratch);
      filter_up(cur, prev, n, scratch + n);
      filter_average(cur, prev, n, bpp, scratch + 2 * n);
      filter_paeth(cur, prev, n, bpp, scratch + 3 * n);
      int best = kNone;
      std::uint64_t best_sum = signed_abs_sum(cand[kNone], n);
      for (int f = kSub; f <= kPaeth; ++f) {
        const std::uint64_t sum = signed_abs_sum(cand[f], n);
        if (sum < best_sum) {
          best_sum = sum;
          best = f;
        }
      }
      out[0] = static_cast<std::uint8_t>(best);
      std::memcpy(out + 1, cand[best], n);
      return;
    }
  }
}

/// Drops the alpha bytes. Each pixel but the last is one 4-byte copy whose fourth byte the
/// next pixel overwrites, so the loop never writes past the row.
void rgba_to_rgb(const std::uint8_t* src, std::size_t pixels, std::uint8_t* dst) {
  for (std::size_t i = 0; i + 1 < pixels; ++i) std::memcpy(dst + 3 * i, src + 4 * i, 4);
  std::memcpy(dst + 3 * (pixels - 1), src + 4 * (pixels - 1), 3);
}

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

/// A growable byte buffer that is never zero-filled: every byte the encoder reads it has
/// written first, and untouched pages of a fresh allocation are never faulted in (the zlib
/// buffer is sized for the worst case but the stream usually fills a small part of it).
class Scratch {
 public:
  std::uint8_t* get(std::size_t n) {
    if (n > size_) {
      data_ = std::make_unique_for_overwrite<std::uint8_t[]>(n);
      size_ = n;
    }
    return data_.get();
  }

 private:
  std::unique_ptr<std::uint8_t[]> data_;
  std::size_t size_ = 0;
};

Error encode_error(std::string message) {
  return make_error(ErrorCode::image_encode, std::move(message));
}

Error decode_error(std::string message) {
  return make_error(ErrorCode::image_decode, std::move(message));
}

Status check(const Image& image, const PngOptions& options) {
  if (image.width < 1 || image.height < 1)
    return encode_error("cannot encode a " + std::to_string(image.width) + " x " +
                        std::to_string(image.height) + " image: both sizes must be at least 1");
  const auto w = static_cast<std::uint64_t>(image.width);
  const auto h = static_cast<std::uint64_t>(image.height);
  // Both are below 2^31, so w * h * 4 fits in 64 bits.
  if (image.rgba.size() != w * h * 4)
    return encode_error("image data has " + std::to_string(image.rgba.size()) + " bytes, but a " +
                        std::to_string(w) + " x " + std::to_string(h) + " RGBA image needs " +
                        std::to_string(w * h * 4));
  if (options.compression != kPngFast && (options.compression < 0 || options.compression > 12))
    return encode_error("PNG compression level " + std::to_string(options.compression) +
                        " is out of range: use kPngFast or 0 (stored) to 12 (smallest)");
  return Ok{};
}

/// One background thread that runs one job at a time: the helper of PngOptions::parallel.
/// Started with the first parallel encode, joined by the encoder's destructor.
class Helper {
 public:
  Helper() : thread_([this] { loop(); }) {}
  ~Helper() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }
  Helper(const Helper&) = delete;
  Helper& operator=(const Helper&) = delete;

  void start(std::function<void()> job) {
    {
      std::lock_guard lock(mutex_);
      job_ = std::move(job);
      done_ = false;
    }
    wake_.notify_one();
  }
  void wait() {
    std::unique_lock lock(mutex_);
    finished_.wait(lock, [this] { return done_; });
  }

 private:
  void loop() {
    std::unique_lock lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return stop_ || job_; });
      if (stop_) return;
      std::function<void()> job = std::move(job_);
      job_ = nullptr;
      lock.unlock();
      job();
      lock.lock();
      done_ = true;
      finished_.notify_one();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::function<void()> job_;
  bool done_ = true;
  bool stop_ = false;
  std::thread thread_;  // last: starts once everything above exists
};

struct ZStreamDeleter {
  void operator()(z_stream* z) const {
    deflateEnd(z);
    delete z;
  }
};

/// Rows [y0, y1) of the image, filtered into `filtered` (each led by its filter-type byte).
/// `rows` holds the zero row and this range's scratch rows: two RGB rows, four adaptive
/// candidates, each row_bytes long.
struct RowFilter {
  const Image* image;
  PngFilter filter;
  bool rgb;
  std::size_t row_bytes, bpp;

  void run(std::size_t y0, std::size_t y1, std::uint8_t* filtered, std::uint8_t* rows) const {
    const auto pixels_per_row = static_cast<std::size_t>(image->width);
    const std::size_t stride = row_bytes + 1;
    const std::uint8_t* zero_row = rows;
    std::uint8_t* rgb_rows = rows + row_bytes;
    std::uint8_t* candidates = rgb_rows + 2 * row_bytes;
    auto source = [&](std::size_t y) { return image->rgba.data() + y * pixels_per_row * 4; };
    const std::uint8_t* prev = zero_row;
    if (y0 > 0) {  // the row above this range, as the filters see it
      prev = source(y0 - 1);
      if (rgb) {
        std::uint8_t* dst = rgb_rows + ((y0 - 1) % 2) * row_bytes;
        rgba_to_rgb(source(y0 - 1), pixels_per_row, dst);
        prev = dst;
      }
    }
    for (std::size_t y = y0; y < y1; ++y) {
      const std::uint8_t* cur = source(y);
      if (rgb) {
        std::uint8_t* dst = rgb_rows + (y % 2) * row_bytes;
        rgba_to_rgb(cur, pixels_per_row, dst);
        cur = dst;
      }
      filter_row(filter, cur, prev, row_bytes, bpp, filtered + y * stride, candidates);
      prev = cur;
    }
  }
};

/// The zlib header libdeflate writes for a level (RFC 1950: CM 8, 32 KiB window, FLEVEL).
void put_zlib_header(std::uint8_t* p, int level) {
  const unsigned flevel = level < 2 ? 0 : level < 6 ? 1 : level == 6 ? 2 : 3;
  unsigned header = (0x78u << 8) | (flevel << 6);
  header += 31 - header % 31;
  p[0] = static_cast<std::uint8_t>(header >> 8);
  p[1] = static_cast<std::uint8_t>(header);
}

/// The fast level's filter for a PngFilter: adaptive is its own per-row choice.
fast_deflate::RowFilter fast_filter(PngFilter filter) {
  switch (filter) {
    case PngFilter::none:
      return fast_deflate::RowFilter::none;
    case PngFilter::up:
      return fast_deflate::RowFilter::up;
    case PngFilter::paeth:
      return fast_deflate::RowFilter::paeth;
    case PngFilter::adaptive:
    case PngFilter::automatic:
      break;
  }
  return fast_deflate::RowFilter::choose;
}

/// Smallest scanline data a parallel encode is worth its synchronisation for.
constexpr std::size_t kParallelMinBytes = std::size_t{256} << 10;
/// The helper's share of the rows: zlib's level 1 is about 1.5x slower per byte than
/// libdeflate's fastest levels, so 2/5 of the rows finish at about the same time. (Not
/// zlib's run-length strategy, though it is as fast on renders: it finds distance-1
/// matches only, and a pattern that repeats from row to row then costs it 20x the bytes.)
constexpr std::size_t kHelperShareNum = 2, kHelperShareDen = 5;

}  // namespace

struct PngEncoder::State {
  std::unique_ptr<libdeflate_compressor, CompressorDeleter> compressor;
  int level = -1;
  Scratch filtered;  // filtered scanlines, each led by its filter-type byte: the zlib input
  Scratch zlib;      // the compressed stream
  Scratch tail;      // parallel: the libdeflate part, before it joins the helper's
  fast_deflate::Workspace fast;                       // the fast level's rows and matches
  fast_deflate::Workspace fast_helper;                // the same, for the helper's segment
  std::vector<std::uint8_t> rows;                     // zero row, RGB rows, adaptive candidates
  std::vector<std::uint8_t> helper_rows;              // the same, for the helper's rows
  std::unique_ptr<z_stream, ZStreamDeleter> zstream;  // the helper's compressor
  /// std::thread::hardware_concurrency() once: glibc reads a /sys file for it on every call.
  unsigned cores = std::thread::hardware_concurrency();
  std::unique_ptr<Helper> helper;  // last: joined before the rest goes
};

PngEncoder::PngEncoder() : state_(std::make_unique<State>()) {}
PngEncoder::~PngEncoder() = default;
PngEncoder::PngEncoder(PngEncoder&&) noexcept = default;
PngEncoder& PngEncoder::operator=(PngEncoder&&) noexcept = default;

Result<std::vector<std::uint8_t>> PngEncoder::encode(const Image& image,
                                                     const PngOptions& options) {
  if (auto st = check(image, options); !st) return st.error();
  if (!state_) state_ = std::make_unique<State>();  // moved from: usable again
  State& s = *state_;

  const auto pixels_per_row = static_cast<std::size_t>(image.width);
  const auto rows = static_cast<std::size_t>(image.height);
  const bool rgb = options.allow_rgb && all_opaque(image.rgba.data(), image.rgba.size() / 4);
  const std::size_t bpp = rgb ? 3 : 4;
  const std::size_t row_bytes = pixels_per_row * bpp;
  const std::size_t stride = row_bytes + 1;
  const std::size_t filtered_size = stride * rows;
  // The fast level's match list holds 32-bit offsets: a larger image goes to libdeflate.
  const bool fast = options.compression == kPngFast && filtered_size < (std::size_t{1} << 32);
  const PngFilter row_filter = options.filter != PngFilter::automatic ? options.filter
                               : fast                                 ? PngFilter::adaptive
                                                                      : PngFilter::up;
  const RowFilter filter{&image, row_filter, rgb, row_bytes, bpp};
  // Zero row, two RGB rows, four adaptive candidates.
  const auto scratch_rows = [&](std::vector<std::uint8_t>& v) {
    v.assign(row_bytes * 7, 0);
    return v.data();
  };

  const int level = options.compression == kPngFast ? 1 : options.compression;
  if (!fast && (!s.compressor || s.level != level)) {
    s.compressor.reset(libdeflate_alloc_compressor(level));
    s.level = s.compressor ? level : -1;
    if (!s.compressor) return encode_error("out of memory allocating the PNG compressor");
  }
  const bool parallel = !fast && options.parallel && level >= 1 && level <= 3 &&
                        filtered_size >= kParallelMinBytes && rows >= 2 &&
                        filtered_size < (std::size_t{1} << 31) && s.cores > 1;
  std::uint8_t* zlib = nullptr;
  std::size_t zlen = 0;
  std::uint8_t* filtered = fast ? nullptr : s.filtered.get(filtered_size);
  const std::size_t fast_split = fast ? fast_deflate::split_row(rows, filtered_size) : 0;
  if (fast && (fast_split == 0 || !options.parallel || s.cores < 2)) {
    zlib = s.zlib.get(fast_deflate::bound(filtered_size));
    zlen = fast_deflate::compress_image(image.rgba.data(), pixels_per_row, rows, bpp,
                                        fast_filter(row_filter), zlib, s.fast);
  } else if (fast) {
    // compress_image's two segments on two threads: the helper writes the second (the same
    // bytes as on one thread), which follows the first's sync flush.
    const auto rf = fast_filter(row_filter);
    const std::size_t tail_size = filtered_size - fast_split * stride;
    zlib = s.zlib.get(fast_deflate::bound(filtered_size));
    std::uint8_t* tail = s.tail.get(fast_deflate::bound(tail_size));
    if (!s.helper) s.helper = std::make_unique<Helper>();
    fast_deflate::Segment second{};
    bool second_ok = false;  // false when its buffers could not be allocated
    s.helper->start([&] {
      try {
        second = fast_deflate::compress_rows(image.rgba.data(), pixels_per_row, fast_split, rows,
                                             bpp, rf, true, tail, s.fast_helper);
        second_ok = true;
      } catch (const std::bad_alloc&) {
      }
    });
    fast_deflate::Segment first{};
    bool first_ok = false;  // caught here too, so that the helper is waited for either way
    try {
      first = fast_deflate::compress_rows(image.rgba.data(), pixels_per_row, 0, fast_split, bpp, rf,
                                          false, zlib + 2, s.fast);
      first_ok = true;
    } catch (const std::bad_alloc&) {
    }
    s.helper->wait();
    if (!first_ok || !second_ok) return encode_error("out of memory in the PNG encoder");
    put_zlib_header(zlib, 1);
    std::memcpy(zlib + 2 + first.bytes, tail, second.bytes);
    zlen = 2 + first.bytes + second.bytes;
    put_u32(zlib + zlen, fast_deflate::combine_adler(first.adler, second.adler, tail_size));
    zlen += 4;
  } else if (!parallel) {
    filter.run(0, rows, filtered, scratch_rows(s.rows));
    const std::size_t bound = libdeflate_zlib_compress_bound(s.compressor.get(), filtered_size);
    zlib = s.zlib.get(bound);
    zlen = libdeflate_zlib_compress(s.compressor.get(), filtered, filtered_size, zlib, bound);
    if (zlen == 0) return encode_error("libdeflate could not compress the image");
  } else {
    // One zlib stream from two deflate streams: the helper's ends in a sync flush (an empty
    // stored block, so it stops on a byte boundary and is not final); libdeflate's, raw and
    // final, follows it byte-aligned. The Adler-32 runs over both in order.
    if (!s.zstream) {
      auto z = std::unique_ptr<z_stream, ZStreamDeleter>(new z_stream{});
      if (deflateInit2(z.get(), 1, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
        z.release();  // deflateInit2 failed: nothing for deflateEnd to free
        return encode_error("out of memory allocating the PNG compressor");
      }
      s.zstream = std::move(z);
    }
    if (!s.helper) s.helper = std::make_unique<Helper>();
    const std::size_t split = rows * kHelperShareNum / kHelperShareDen;
    const std::size_t head_size = split * stride;
    z_stream& z = *s.zstream;
    const std::size_t head_bound = deflateBound(&z, static_cast<uLong>(head_size)) + 16;
    const std::size_t tail_bound =
        libdeflate_deflate_compress_bound(s.compressor.get(), filtered_size - head_size);
    zlib = s.zlib.get(2 + head_bound + tail_bound + 4);
    std::uint8_t* helper_rows = scratch_rows(s.helper_rows);
    std::uint8_t* main_rows = scratch_rows(s.rows);
    std::uint8_t* tail = s.tail.get(tail_bound);  // everything allocated before the helper runs
    std::size_t head_len = 0;
    std::uint32_t head_adler = 1;
    bool head_ok = false;
    s.helper->start([&] {
      filter.run(0, split, filtered, helper_rows);
      deflateReset(&z);
      z.next_in = filtered;
      z.avail_in = static_cast<uInt>(head_size);
      z.next_out = zlib + 2;
      z.avail_out = static_cast<uInt>(head_bound);
      head_ok = deflate(&z, Z_SYNC_FLUSH) == Z_OK && z.avail_in == 0 && z.avail_out > 0;
      head_len = head_bound - z.avail_out;
      head_adler = libdeflate_adler32(1, filtered, head_size);
    });
    filter.run(split, rows, filtered, main_rows);
    const std::size_t tail_len = libdeflate_deflate_compress(
        s.compressor.get(), filtered + head_size, filtered_size - head_size, tail, tail_bound);
    s.helper->wait();
    if (!head_ok || tail_len == 0) return encode_error("the PNG compressor failed");
    put_zlib_header(zlib, level);
    std::memcpy(zlib + 2 + head_len, tail, tail_len);
    const std::uint32_t adler =
        libdeflate_adler32(head_adler, filtered + head_size, filtered_size - head_size);
    zlen = 2 + head_len + tail_len;
    put_u32(zlib + zlen, adler);
    zlen += 4;
  }

  // A chunk holds at most 2^31 - 1 bytes: a larger stream goes over consecutive IDATs.
  const std::size_t idat_chunks = (zlen + kMaxChunk - 1) / kMaxChunk;
  constexpr std::size_t kIhdrChunk = 12 + 13;
  std::vector<std::uint8_t> out;
  out.reserve(kSignature.size() + kIhdrChunk + 12 * idat_chunks + zlen + 12);
  out.assign(kSignature.begin(), kSignature.end());

  std::uint8_t ihdr[13];
  put_u32(ihdr, static_cast<std::uint32_t>(image.width));
  put_u32(ihdr + 4, static_cast<std::uint32_t>(image.height));
  ihdr[8] = 8;            // bit depth
  ihdr[9] = rgb ? 2 : 6;  // colour type: truecolour, or truecolour with alpha
  ihdr[10] = 0;           // compression method: deflate
  ihdr[11] = 0;           // filter method: adaptive (per-row filter types)
  ihdr[12] = 0;           // no interlace
  append_chunk(out, "IHDR", ihdr, sizeof ihdr);
  for (std::size_t at = 0; at < zlen; at += kMaxChunk)
    append_chunk(out, "IDAT", zlib + at, std::min(kMaxChunk, zlen - at));
  append_chunk(out, "IEND", nullptr, 0);
  return out;
}

Result<std::vector<std::uint8_t>> encode_png(const Image& image, const PngOptions& options) {
  return PngEncoder().encode(image, options);
}

Result<Image> decode_png(std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return decode_error("no PNG data: the input is empty");
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size()))
    return decode_error(std::string("not a readable PNG: ") + png.message);
  if (std::uint64_t{png.width} * png.height > kMaxDecodePixels) {
    const std::string message = "PNG of " + std::to_string(png.width) + " x " +
                                std::to_string(png.height) + " pixels is larger than " +
                                std::to_string(kMaxDecodePixels) + " pixels";
    png_image_free(&png);
    return decode_error(message);
  }
  png.format = PNG_FORMAT_RGBA;
  Image image;
  image.width = static_cast<int>(png.width);
  image.height = static_cast<int>(png.height);
  image.rgba.resize(PNG_IMAGE_SIZE(png));
  // finish_read frees the png_image's internals whether it succeeds or not.
  if (!png_image_finish_read(&png, nullptr, image.rgba.data(), 0, nullptr))
    return decode_error(std::string("corrupt PNG: ") + png.message);
  return image;
}

}  // namespace shadepipe
