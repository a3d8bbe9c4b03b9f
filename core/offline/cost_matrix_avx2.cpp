// The cost-matrix tile kernel for AVX2 + FMA (8 lanes), compiled for that ISA whatever the
// build's flags (core/offline/target_region.h) and run only where the CPU has it (isa.h).
#include <bit>

#include "core/offline/cost_matrix_layout.h"
#include "core/offline/target_region.h"

#if MOTEX_X86
#include <immintrin.h>

MOTEX_TARGET_PUSH("avx2,fma,popcnt")
namespace motex::detail::cost {
namespace avx2 {

#include "core/offline/cost_matrix_reduce_x86.inl"

struct Simd {
    using F = __m256;
    using M = __m256;
    static constexpr uint32_t W = 8;
    static F load(const float* p) { return _mm256_load_ps(p); }
    static F set1(float x) { return _mm256_set1_ps(x); }
    static F zero() { return _mm256_setzero_ps(); }
    static F sub(F a, F b) { return _mm256_sub_ps(a, b); }
    static F add(F a, F b) { return _mm256_add_ps(a, b); }
    static F mul(F a, F b) { return _mm256_mul_ps(a, b); }
    static F fmadd(F a, F b, F c) { return _mm256_fmadd_ps(a, b, c); }
    static F max(F a, F b) { return _mm256_max_ps(a, b); }
    static M gt(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
    static uint32_t count_lt0(M m, F a) {
        return uint32_t(
            std::popcount(uint32_t(_mm256_movemask_ps(_mm256_and_ps(m, _mm256_cmp_ps(a, zero(), _CMP_LT_OQ))))));
    }
    static uint32_t count_gt0(M m, F a) {
        return uint32_t(
            std::popcount(uint32_t(_mm256_movemask_ps(_mm256_and_ps(m, _mm256_cmp_ps(a, zero(), _CMP_GT_OQ))))));
    }
    static float hsum(F v) { return hsum256(v); }
    static float hmax(F v) { return hmax256(v); }
};

#include "core/offline/cost_matrix_tiles.inl"

}   // namespace avx2

void process_tile_avx2(const PhaseBuffer& buf, uint32_t c1, uint32_t bi, uint32_t bj, float thr2, PairAcc* acc) {
    avx2::process_tile(buf, c1, bi, bj, thr2, acc);
}

}   // namespace motex::detail::cost
MOTEX_TARGET_POP

#else   // not x86: never chosen (isa_supported), kept callable

namespace motex::detail::cost {
void process_tile_avx2(const PhaseBuffer& buf, uint32_t c1, uint32_t bi, uint32_t bj, float thr2, PairAcc* acc) {
    process_tile_scalar(buf, c1, bi, bj, thr2, acc);
}
}   // namespace motex::detail::cost

#endif
