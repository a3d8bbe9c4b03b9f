#include "core/runtime/motion_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace motex {

namespace {

// The per-vertex loops below run over kLanes vertices at a time with one accumulator per lane,
// so the compiler vectorizes them (a max, integer counts, and sums in double) without
// reassociating anything: each lane adds its own vertices in order, the lanes are added last.
// The max and the counts are exact in any order; the sums differ from one sequential sum only
// in the last bits of a double.
constexpr uint32_t kLanes = 16;

template <class PerVertex>
inline __attribute__((always_inline)) void for_vertices_in_lanes(uint32_t vertex_count, const PerVertex& per_vertex) {
    // size_t vertex numbers: addresses affine in the lane, no 32-bit wrap for the vectorizer to fear.
    size_t v = 0;
    for (; v + kLanes <= vertex_count; v += kLanes)
        for (uint32_t j = 0; j < kLanes; ++j) per_vertex(v + j, j);
    for (uint32_t j = 0; v < vertex_count; ++v, ++j) per_vertex(v, j);   // fewer than kLanes left
}

float lanes_max(const float (&x)[kLanes]) {
    float m = 0;
    for (float v : x) m = std::max(m, v);
    return m;
}

}   // namespace

float max_second_difference(const float* a, const float* b, const float* c, uint32_t vertex_count) {
    float best[kLanes] = {};
    for_vertices_in_lanes(vertex_count, [&](size_t v, uint32_t j) {
        float s = 0;
        for (int k = 0; k < 3; ++k) {
            // (c - b) - (b - a), as step_figures: the same bits for a source step replayed,
            // forwards or backwards (a retrace), as the limit taken from the source.
            const float d = (c[3 * v + k] - b[3 * v + k]) - (b[3 * v + k] - a[3 * v + k]);
            s += d * d;
        }
        best[j] = s > best[j] ? s : best[j];
    });
    return std::sqrt(lanes_max(best));
}

namespace {

struct Reversals {
    uint32_t moving = 0, flips = 0;
};

// Vertices moving more than `moving_speed` in both steps a->b and b->c, and those of them whose
// two step vectors have cos < -0.5.
Reversals count_reversals(const float* a, const float* b, const float* c, uint32_t vertex_count, float moving_speed) {
    const float m2 = moving_speed * moving_speed;
    Reversals r;
    for (uint32_t v = 0; v < vertex_count; ++v) {
        float d1[3], d2[3];
        for (int k = 0; k < 3; ++k) {
            d1[k] = b[3 * v + k] - a[3 * v + k];
            d2[k] = c[3 * v + k] - b[3 * v + k];
        }
        float n1 = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2];
        float n2 = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2];
        if (n1 <= m2 || n2 <= m2) continue;
        ++r.moving;
        float dot = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2];
        // cos < -0.5  <=>  dot < -0.5 |d1||d2|  <=>  dot < 0 && dot^2 > 0.25 n1 n2
        if (dot < 0 && dot * dot > 0.25f * n1 * n2) ++r.flips;
    }
    return r;
}

}   // namespace

float flip_share(const float* a, const float* b, const float* c, uint32_t vertex_count, float moving_speed) {
    const Reversals r = count_reversals(a, b, c, vertex_count, moving_speed);
    if (r.moving == 0 || float(r.moving) < kMinMovingShare * float(vertex_count)) return 0;
    return float(r.flips) / float(r.moving);
}

float reversal_share(const float* a, const float* b, const float* c, uint32_t vertex_count, float moving_speed) {
    const Reversals r = count_reversals(a, b, c, vertex_count, moving_speed);
    return r.moving == 0 ? 0.0f : float(r.flips) / float(r.moving);
}

StepFigures step_figures(const float* a, const float* b, const float* c, uint32_t vertex_count, float moving_speed) {
    const float m2 = moving_speed * moving_speed;
    float best[kLanes] = {};
    double length[kLanes] = {};
    uint32_t moving[kLanes] = {}, flips[kLanes] = {};
    for_vertices_in_lanes(vertex_count, [&](size_t v, uint32_t j) {
        const float* pa = a + 3 * v;
        const float* pb = b + 3 * v;
        const float* pc = c + 3 * v;
        const float d10 = pb[0] - pa[0], d11 = pb[1] - pa[1], d12 = pb[2] - pa[2];
        const float d20 = pc[0] - pb[0], d21 = pc[1] - pb[1], d22 = pc[2] - pb[2];
        const float e0 = d20 - d10, e1 = d21 - d11, e2 = d22 - d12;
        const float accel = e0 * e0 + e1 * e1 + e2 * e2;
        best[j] = accel > best[j] ? accel : best[j];
        const float n1 = d10 * d10 + d11 * d11 + d12 * d12;
        const float n2 = d20 * d20 + d21 * d21 + d22 * d22;
        length[j] += double(std::sqrt(n2));
        // Branch-free: moving in both steps, and of those, cos < -0.5 (dot < 0, dot^2 > n1 n2 / 4).
        const float dot = d10 * d20 + d11 * d21 + d12 * d22;
        const uint32_t is_moving = uint32_t(n1 > m2) & uint32_t(n2 > m2);
        moving[j] += is_moving;
        flips[j] += is_moving & uint32_t(dot < 0) & uint32_t(dot * dot > 0.25f * n1 * n2);
    });
    double sum = 0;
    uint32_t moved = 0, flipped = 0;
    for (uint32_t j = 0; j < kLanes; ++j) {
        sum += length[j];
        moved += moving[j];
        flipped += flips[j];
    }
    StepFigures f;
    f.accel = std::sqrt(lanes_max(best));
    f.reversal = moved == 0 ? 0.0f : float(flipped) / float(moved);
    f.step_out = vertex_count ? float(sum / vertex_count) : 0.0f;
    return f;
}

float mean_step_length(const float* a, const float* b, uint32_t vertex_count) {
    double length[kLanes] = {};
    for_vertices_in_lanes(vertex_count, [&](size_t v, uint32_t j) {
        const float dx = b[3 * v] - a[3 * v], dy = b[3 * v + 1] - a[3 * v + 1], dz = b[3 * v + 2] - a[3 * v + 2];
        length[j] += double(std::sqrt(dx * dx + dy * dy + dz * dz));
    });
    double sum = 0;
    for (double l : length) sum += l;
    return vertex_count ? float(sum / vertex_count) : 0.0f;
}

float rms_distance(const float* a, const float* b, uint32_t vertex_count) {
    double sum = 0;
    for (uint32_t i = 0; i < 3 * vertex_count; ++i) sum += double(b[i] - a[i]) * double(b[i] - a[i]);
    return vertex_count ? float(std::sqrt(sum / vertex_count)) : 0.0f;
}

bool plays_as_loop(const FrameView& src) {
    const uint32_t n = src.frame_count, nv = src.vertex_count;
    if (n < 4) return false;
    float max_step = 0, max_accel = 0;
    for (uint32_t f = 0; f + 1 < n; ++f)
        max_step = std::max(max_step, mean_step_length(src.frame(f), src.frame(f + 1), nv));
    for (uint32_t f = 1; f + 1 < n; ++f)
        max_accel = std::max(max_accel, max_second_difference(src.frame(f - 1), src.frame(f), src.frame(f + 1), nv));
    const float wrap = mean_step_length(src.frame(n - 1), src.frame(0), nv);
    const float a1 = max_second_difference(src.frame(n - 2), src.frame(n - 1), src.frame(0), nv);
    const float a2 = max_second_difference(src.frame(n - 1), src.frame(0), src.frame(1), nv);
    return wrap <= 1.5f * max_step && std::max(a1, a2) <= 1.5f * max_accel;
}

MotionStats source_stats(const FrameView& src) {
    MotionStats s;
    const uint32_t n = src.frame_count, nv = src.vertex_count;
    double sum = 0;
    float lo[3], hi[3];
    std::fill(lo, lo + 3, std::numeric_limits<float>::max());
    std::fill(hi, hi + 3, std::numeric_limits<float>::lowest());
    for (uint32_t f = 0; f < n; ++f) {
        const float* x = src.frame(f);
        for (uint32_t i = 0; i < nv * 3; ++i) {
            lo[i % 3] = std::min(lo[i % 3], x[i]);
            hi[i % 3] = std::max(hi[i % 3], x[i]);
        }
        if (f + 1 < n) {
            const float* y = src.frame(f + 1);
            for (uint32_t i = 0; i < nv * 3; ++i) sum += double(y[i] - x[i]) * double(y[i] - x[i]);
        }
    }
    s.diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                           (hi[2] - lo[2]) * (hi[2] - lo[2]));
    s.rms_step = n > 1 ? float(std::sqrt(sum / (double(n - 1) * nv))) : 0.0f;
    if (!(s.rms_step > 0)) s.rms_step = s.diagonal > 0 ? 1e-6f * s.diagonal : 1.0f;
    // Reversals count every vertex that moves at all: a body that slows, stops and comes back
    // (a spline overshooting) is exactly the case a fraction of the RMS step would miss.
    s.moving_speed = kReversalMovingOfDiagonal * s.diagonal;
    double speed = 0;
    for (uint32_t f = 0; f + 1 < n; ++f) speed += mean_step_length(src.frame(f), src.frame(f + 1), nv);
    s.mean_speed = n > 1 ? float(speed / (n - 1)) : 0.0f;
    for (uint32_t f = 1; f + 1 < n; ++f) {
        s.max_accel =
            std::max(s.max_accel, max_second_difference(src.frame(f - 1), src.frame(f), src.frame(f + 1), nv));
        s.max_flip_share = std::max(
            s.max_flip_share, reversal_share(src.frame(f - 1), src.frame(f), src.frame(f + 1), nv, s.moving_speed));
    }
    if (!(s.max_accel > 0)) s.max_accel = s.rms_step;
    return s;
}

}   // namespace motex
