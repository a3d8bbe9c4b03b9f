// The portable cost-matrix tile kernel: one lane at a time (the compiler may still vectorize it
// for the build's own target flags). Always available; the fallback of run-time dispatch.
#include <bit>

#include "core/offline/cost_matrix_layout.h"

namespace motex::detail::cost {
namespace scalar {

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

#include "core/offline/cost_matrix_tiles.inl"

}   // namespace scalar

void process_tile_scalar(const PhaseBuffer& buf, uint32_t c1, uint32_t bi, uint32_t bj, float thr2, PairAcc* acc) {
    scalar::process_tile(buf, c1, bi, bj, thr2, acc);
}

}   // namespace motex::detail::cost
