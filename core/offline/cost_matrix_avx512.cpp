// The cost-matrix tile kernel for AVX-512F (16 lanes, compare masks + popcount for the reversal
// counts), compiled for that ISA whatever the build's flags (core/offline/target_region.h) and
// run only where the CPU and OS have it (isa.h).
#include <bit>

#include "core/offline/cost_matrix_layout.h"
#include "core/offline/target_region.h"

#if MOTEX_X86
// GCC 12's AVX-512 intrinsics trip -Wmaybe-uninitialized (_mm512_undefined_* inside the headers).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>

MOTEX_TARGET_PUSH("avx512f,avx2,fma,popcnt")
namespace motex::detail::cost {
namespace avx512 {

#include "core/offline/cost_matrix_reduce_x86.inl"

struct Simd {
    using F = __m512;
    using M = __mmask16;
    static constexpr uint32_t W = 16;
    static F load(const float* p) { return _mm512_load_ps(p); }
    static F set1(float x) { return _mm512_set1_ps(x); }
    static F zero() { return _mm512_setzero_ps(); }
    static F sub(F a, F b) { return _mm512_sub_ps(a, b); }
    static F add(F a, F b) { return _mm512_add_ps(a, b); }
    static F mul(F a, F b) { return _mm512_mul_ps(a, b); }
    static F fmadd(F a, F b, F c) { return _mm512_fmadd_ps(a, b, c); }
    static F max(F a, F b) { return _mm512_max_ps(a, b); }
    static M gt(F a, F b) { return _mm512_cmp_ps_mask(a, b, _CMP_GT_OQ); }
    static uint32_t count_lt0(M m, F a) {
        return uint32_t(std::popcount(uint32_t(_mm512_mask_cmp_ps_mask(m, a, zero(), _CMP_LT_OQ))));
    }
    static uint32_t count_gt0(M m, F a) {
        return uint32_t(std::popcount(uint32_t(_mm512_mask_cmp_ps_mask(m, a, zero(), _CMP_GT_OQ))));
    }
    // (Not _mm512_reduce_*_ps: GCC 12 warns about them with -Wmaybe-uninitialized.)
    static __m256 high(F v) { return _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(v), 1)); }
    static float hsum(F v) { return hsum256(_mm256_add_ps(_mm512_castps512_ps256(v), high(v))); }
    static float hmax(F v) { return hmax256(_mm256_max_ps(_mm512_castps512_ps256(v), high(v))); }
};

#include "core/offline/cost_matrix_tiles.inl"

}   // namespace avx512

void process_tile_avx512(const PhaseBuffer& buf, uint32_t c1, uint32_t bi, uint32_t bj, float thr2, PairAcc* acc) {
    avx512::process_tile(buf, c1, bi, bj, thr2, acc);
}

}   // namespace motex::detail::cost
MOTEX_TARGET_POP

#else   // not x86: never chosen (isa_supported), kept callable

namespace motex::detail::cost {
void process_tile_avx512(const PhaseBuffer& buf, uint32_t c1, uint32_t bi, uint32_t bj, float thr2, PairAcc* acc) {
    process_tile_scalar(buf, c1, bi, bj, thr2, acc);
}
}   // namespace motex::detail::cost

#endif
