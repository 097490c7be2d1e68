// The fast PNG level's compressor for AVX2 (image/fast_deflate_impl.hpp): this file alone is
// compiled with -mavx2 -mbmi -mbmi2 -mpopcnt (render/CMakeLists.txt), and best_kernels() takes
// it only where the CPU reports all four. 32 bytes per register: the filters, the match
// search's equal-byte masks and the literal classes take half the instructions of SSE2's, the
// filter choice two samples per register, the RGB conversion eight pixels per shuffle; the
// counts of literal classes use POPCNT, the bit writer's shifts BMI2's. Same bytes as SSE2's
// (S1: 0.78x the SSE2 build's time).
#include <immintrin.h>

#include "image/fast_deflate_impl.hpp"

namespace shadepipe::fast_deflate {
namespace {

__m128i load16(const std::uint8_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

/// fast_deflate_impl.hpp's vector type for AVX2.
struct Avx2 {
  using Reg = __m256i;
  static constexpr std::size_t kWidth = 32;
  static Reg load(const std::uint8_t* p) {
    return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  }
  static void store(std::uint8_t* p, Reg v) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v);
  }
  static Reg samples(const std::uint8_t* p) {
    return _mm256_inserti128_si256(_mm256_castsi128_si256(load16(p)), load16(p + kChoiceStep), 1);
  }
  static Reg zero() { return _mm256_setzero_si256(); }
  static Reg set1(char v) { return _mm256_set1_epi8(v); }
  static Reg eq8(Reg a, Reg b) { return _mm256_cmpeq_epi8(a, b); }
  static Reg sub8(Reg a, Reg b) { return _mm256_sub_epi8(a, b); }
  static Reg avg8(Reg a, Reg b) { return _mm256_avg_epu8(a, b); }
  static Reg and_(Reg a, Reg b) { return _mm256_and_si256(a, b); }
  static Reg or_(Reg a, Reg b) { return _mm256_or_si256(a, b); }
  static Reg xor_(Reg a, Reg b) { return _mm256_xor_si256(a, b); }
  static Reg andnot(Reg a, Reg b) { return _mm256_andnot_si256(a, b); }
  // Unpack and pack both work within each 128-bit lane, so packs16 restores unpack's order.
  static Reg unpacklo8(Reg a, Reg b) { return _mm256_unpacklo_epi8(a, b); }
  static Reg unpackhi8(Reg a, Reg b) { return _mm256_unpackhi_epi8(a, b); }
  static Reg sub16(Reg a, Reg b) { return _mm256_sub_epi16(a, b); }
  static Reg add16(Reg a, Reg b) { return _mm256_add_epi16(a, b); }
  static Reg max16(Reg a, Reg b) { return _mm256_max_epi16(a, b); }
  static Reg cmpgt16(Reg a, Reg b) { return _mm256_cmpgt_epi16(a, b); }
  static Reg packs16(Reg a, Reg b) { return _mm256_packs_epi16(a, b); }
  static std::uint32_t movemask8(Reg v) {
    return static_cast<std::uint32_t>(_mm256_movemask_epi8(v));
  }
  static std::size_t sum_bytes(Reg v) {
    const __m256i s = _mm256_sad_epu8(v, _mm256_setzero_si256());
    return static_cast<std::size_t>(_mm256_extract_epi64(s, 0) + _mm256_extract_epi64(s, 1) +
                                    _mm256_extract_epi64(s, 2) + _mm256_extract_epi64(s, 3));
  }
  static void rgba_to_rgb(const std::uint8_t* src, std::size_t pixels, std::uint8_t* dst);
};

/// Eight pixels per step: each lane's four pixels shuffled to its first 12 bytes, the two
/// lanes' 12 bytes joined, and 32 bytes stored, whose last 8 the next step overwrites (so a
/// step stores only where 32 bytes fit the row); the last pixels one at a time.
void Avx2::rgba_to_rgb(const std::uint8_t* src, std::size_t pixels, std::uint8_t* dst) {
  const __m256i shuffle = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
                                           0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  const __m256i join = _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 3, 7);
  std::size_t i = 0;
  for (; 3 * i + 32 <= 3 * pixels; i += 8) {
    const __m256i rgb = _mm256_shuffle_epi8(Avx2::load(src + 4 * i), shuffle);
    Avx2::store(dst + 3 * i, _mm256_permutevar8x32_epi32(rgb, join));
  }
  rgba_to_rgb_bytes(src, i, pixels, dst);
}

}  // namespace

const Kernels* avx2_kernels() {
  static const Kernels kernels = make_kernels<Avx2>("avx2");
  static const bool supported = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi") &&
                                __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("popcnt");
  return supported ? &kernels : nullptr;
}

}  // namespace shadepipe::fast_deflate
