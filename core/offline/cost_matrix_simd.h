// The vector flavours of the cost-matrix kernel (core/offline/cost_matrix.cpp): AVX-512 (16 lanes,
// compare masks + popcount), AVX2 (8 lanes) or a scalar fallback, chosen at compile time by the
// including file's target flags. Only cost_matrix.cpp includes it.
#pragma once
#include <bit>
#include <cstdint>

#if defined(__AVX512F__) || defined(__AVX2__)
// GCC 12's AVX-512 intrinsics trip -Wmaybe-uninitialized (_mm512_undefined_* inside the headers).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#endif

namespace motex::detail::cost_simd {

#if defined(__AVX512F__) || defined(__AVX2__)
inline float hsum256(__m256 v) {
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
}
inline float hmax256(__m256 v) {
    __m128 s = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    s = _mm_max_ps(s, _mm_movehl_ps(s, s));
    s = _mm_max_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
}
#endif

#if defined(__AVX512F__)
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
#elif defined(__AVX2__)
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
#else
// Portable fallback: one lane at a time (the compiler may vectorize the loops).
struct Simd {
    using F = float;
    using M = bool;
    static constexpr uint32_t W = 1;
    static F load(const float* p) { return *p; }
    static F set1(float x) { return x; }
    static F zero() { return 0.0f; }
    static F sub(F a, F b) { return a - b; }
    static F add(F a, F b) { return a + b; }
    static F mul(F a, F b) { return a * b; }
    static F fmadd(F a, F b, F c) { return a * b + c; }
    static F max(F a, F b) { return a > b ? a : b; }
    static M gt(F a, F b) { return a > b; }
    static uint32_t count_lt0(M m, F a) { return uint32_t(m && a < 0.0f); }
    static uint32_t count_gt0(M m, F a) { return uint32_t(m && a > 0.0f); }
    static float hsum(F v) { return v; }
    static float hmax(F v) { return v; }
};
#endif

}   // namespace motex::detail::cost_simd
