// The fast PNG level (image/fast_deflate.hpp): its compressor (image/fast_deflate_impl.hpp)
// compiled for the baseline instruction set, SSE2 on x86-64 (plain bytes elsewhere), and the
// choice of the kernels at run time: the AVX2 ones (image/fast_deflate_avx2.cpp) where the
// CPU has AVX2, BMI1, BMI2 and POPCNT.
#include "image/fast_deflate.hpp"

#include "image/fast_deflate_impl.hpp"

#include <zlib.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#include <tmmintrin.h>
#endif

namespace shadepipe::fast_deflate {
namespace {

/// Plain bytes: the compressor's byte-wise paths (the baseline off x86; for tests elsewhere).
struct Bytes {
  using Reg = int;
  static constexpr std::size_t kWidth = 0;
  static void rgba_to_rgb(const std::uint8_t* src, std::size_t pixels, std::uint8_t* dst) {
    rgba_to_rgb_bytes(src, 0, pixels, dst);
  }
};

#if defined(__SSE2__)
__m128i load16(const std::uint8_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

#if defined(__GNUC__) || defined(__clang__)
/// Four pixels per shuffle (SSSE3's pshufb), each 16-byte store's last 4 bytes overwritten by
/// the next; the last pixels one at a time.
__attribute__((target("ssse3"))) void rgba_to_rgb_ssse3(const std::uint8_t* src, std::size_t pixels,
                                                        std::uint8_t* dst) {
  const __m128i shuffle = _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  std::size_t i = 0;
  for (; i + 6 <= pixels; i += 4)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + 3 * i),
                     _mm_shuffle_epi8(load16(src + 4 * i), shuffle));
  rgba_to_rgb_bytes(src, i, pixels, dst);
}
#endif

/// Drops the alpha bytes of a row, with SSSE3 where the CPU has it.
void rgba_to_rgb(const std::uint8_t* src, std::size_t pixels, std::uint8_t* dst) {
#if defined(__GNUC__) || defined(__clang__)
  static const bool ssse3 = __builtin_cpu_supports("ssse3");
  if (ssse3) return rgba_to_rgb_ssse3(src, pixels, dst);
#endif
  rgba_to_rgb_bytes(src, 0, pixels, dst);
}

/// fast_deflate_impl.hpp's vector type for SSE2.
struct Sse2 {
  using Reg = __m128i;
  static constexpr std::size_t kWidth = 16;
  static Reg load(const std::uint8_t* p) { return load16(p); }
  static void store(std::uint8_t* p, Reg v) { _mm_storeu_si128(reinterpret_cast<__m128i*>(p), v); }
  static Reg samples(const std::uint8_t* p) { return load16(p); }
  static Reg zero() { return _mm_setzero_si128(); }
  static Reg set1(char v) { return _mm_set1_epi8(v); }
  static Reg eq8(Reg a, Reg b) { return _mm_cmpeq_epi8(a, b); }
  static Reg sub8(Reg a, Reg b) { return _mm_sub_epi8(a, b); }
  static Reg avg8(Reg a, Reg b) { return _mm_avg_epu8(a, b); }
  static Reg and_(Reg a, Reg b) { return _mm_and_si128(a, b); }
  static Reg or_(Reg a, Reg b) { return _mm_or_si128(a, b); }
  static Reg xor_(Reg a, Reg b) { return _mm_xor_si128(a, b); }
  static Reg andnot(Reg a, Reg b) { return _mm_andnot_si128(a, b); }
  static Reg unpacklo8(Reg a, Reg b) { return _mm_unpacklo_epi8(a, b); }
  static Reg unpackhi8(Reg a, Reg b) { return _mm_unpackhi_epi8(a, b); }
  static Reg sub16(Reg a, Reg b) { return _mm_sub_epi16(a, b); }
  static Reg add16(Reg a, Reg b) { return _mm_add_epi16(a, b); }
  static Reg max16(Reg a, Reg b) { return _mm_max_epi16(a, b); }
  static Reg cmpgt16(Reg a, Reg b) { return _mm_cmpgt_epi16(a, b); }
  static Reg packs16(Reg a, Reg b) { return _mm_packs_epi16(a, b); }
  static std::uint32_t movemask8(Reg v) { return static_cast<std::uint32_t>(_mm_movemask_epi8(v)); }
  static std::size_t sum_bytes(Reg v) {
    const __m128i s = _mm_sad_epu8(v, _mm_setzero_si128());
    return static_cast<std::size_t>(_mm_cvtsi128_si32(s) + _mm_cvtsi128_si32(_mm_srli_si128(s, 8)));
  }
  static void rgba_to_rgb(const std::uint8_t* src, std::size_t pixels, std::uint8_t* dst) {
    fast_deflate::rgba_to_rgb(src, pixels, dst);
  }
};
using Baseline = Sse2;
#else
using Baseline = Bytes;
#endif

}  // namespace

const Kernels& portable_kernels() {
  static const Kernels kernels = make_kernels<Bytes>("bytes");
  return kernels;
}

const Kernels& baseline_kernels() {
  if constexpr (Baseline::kWidth == 0) {
    return portable_kernels();
  } else {
    static const Kernels kernels = make_kernels<Baseline>("sse2");
    return kernels;
  }
}

#if !defined(SHADEPIPE_HAVE_AVX2_KERNELS)
const Kernels* avx2_kernels() {
  return nullptr;
}
#endif

const Kernels& best_kernels() {
  static const Kernels& kernels = avx2_kernels() ? *avx2_kernels() : baseline_kernels();
  return kernels;
}

std::size_t bound(std::size_t n) {
  // Every literal costs at most kMaxLitLenBits, a match of at least 3 bytes at most
  // 12 + 5 + 1 bits: at most 12 bits a byte either way. Two segments' block headers and a sync
  // flush, 4 Adler-32 bytes and 8 bytes of slack for the bit writer's whole-word stores.
  return 2 * kHeaderBound + 5 + (n * kMaxLitLenBits + 7) / 8 + 4 + 8 + 8;
}

std::size_t split_row(std::size_t height, std::size_t scanline_bytes) {
  constexpr std::size_t kTwoSegmentsFrom = std::size_t{256} << 10;
  return height >= 2 && scanline_bytes >= kTwoSegmentsFrom ? height / 2 : 0;
}

Segment compress_rows(const std::uint8_t* rgba, std::size_t width, std::size_t y0, std::size_t y1,
                      std::size_t bpp, RowFilter filter, bool last, std::uint8_t* out,
                      Workspace& work) {
  const Kernels& kernels = work.kernels ? *work.kernels : best_kernels();
  return kernels.compress_rows(rgba, width, y0, y1, bpp, filter, last, out, work);
}

std::uint32_t combine_adler(std::uint32_t first, std::uint32_t second, std::size_t second_bytes) {
  return static_cast<std::uint32_t>(
      adler32_combine(first, second, static_cast<z_off_t>(second_bytes)));
}

std::size_t compress_image(const std::uint8_t* rgba, std::size_t width, std::size_t height,
                           std::size_t bpp, RowFilter filter, std::uint8_t* out, Workspace& work) {
  const std::size_t stride = width * bpp + 1;
  const std::size_t split = split_row(height, stride * height);
  put_zlib_header(out);
  std::uint8_t* at = out + 2;
  std::uint32_t adler = 1;
  std::size_t y = 0;
  for (const std::size_t end : {split, height}) {
    if (end == y && end != height) continue;  // no first segment (but always a last one)
    const Segment s = compress_rows(rgba, width, y, end, bpp, filter, end == height, at, work);
    adler = y == 0 ? s.adler : combine_adler(adler, s.adler, stride * (end - y));
    at += s.bytes;
    y = end;
  }
  return static_cast<std::size_t>(put_adler(at, adler) - out);
}

std::size_t compress(const std::uint8_t* in, std::size_t n, std::size_t pixel_bytes,
                     std::uint8_t* out, Workspace& work) {
  const Kernels& kernels = work.kernels ? *work.kernels : best_kernels();
  return kernels.compress(in, n, pixel_bytes, out, work);
}

}  // namespace shadepipe::fast_deflate
