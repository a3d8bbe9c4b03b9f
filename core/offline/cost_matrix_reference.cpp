// reference_cost_matrix: the plain triple loop over (i, j, vertex) of the cost definition
// in cost_matrix.h, in the sequence's own xyz-interleaved layout, single thread, double
// accumulation. The oracle of the tests and the baseline of bench_cost_matrix.
#include <algorithm>
#include <cmath>

#include "core/offline/cost_matrix.h"

namespace motex {

namespace {

struct RefData {
    const MeshSequence& seq;
    const Kinematics& k;
    std::vector<float> unit;        // unit velocities, same layout as positions
    std::vector<uint32_t> moving;   // per frame: vertices moving
    float threshold;                // moving_threshold * step
};

RefData prepare(const MeshSequence& seq, const Kinematics& k, const CostParams& params) {
    RefData d{seq, k, std::vector<float>(k.velocity.size()), std::vector<uint32_t>(seq.frame_count),
              params.moving_threshold * k.step};
    const size_t m = seq.floats_per_frame();
    for (uint32_t f = 0; f < seq.frame_count; ++f)
        for (uint32_t v = 0; v < seq.vertex_count; ++v) {
            const size_t o = f * m + size_t(v) * 3;
            if (detail::unit_velocity(&k.velocity[o], d.threshold, &d.unit[o])) ++d.moving[f];
        }
    return d;
}

CostTerms terms(const RefData& d, const CostParams& params, uint32_t i, uint32_t j) {
    CostTerms t;
    if (i == j) return t;
    const MeshSequence& seq = d.seq;
    const float* xi = seq.frame(i);
    const float* xj = seq.frame(j);
    const size_t m = seq.floats_per_frame();
    const float* ui = d.unit.data() + i * m;
    const float* uj = d.unit.data() + j * m;
    const float* ai = d.k.acceleration.data() + i * m;
    const float* aj = d.k.acceleration.data() + j * m;
    const float* vi = d.k.velocity.data() + i * m;
    const double thr2 = double(d.threshold) * double(d.threshold);
    double p = 0, u = 0, a = 0;
    uint32_t against = 0;
    for (uint32_t v = 0; v < seq.vertex_count; ++v) {
        double dp2 = 0, du2 = 0, da2 = 0, dot = 0;
        for (int c = 0; c < 3; ++c) {
            const size_t o = size_t(v) * 3 + c;
            const double dp = double(xj[o]) - double(xi[o]);
            const double du = double(ui[o]) - double(uj[o]);
            const double da = double(ai[o]) - double(aj[o]);
            dp2 += dp * dp;
            du2 += du * du;
            da2 += da * da;
            dot += double(vi[o]) * dp;
        }
        p += dp2;
        u = std::max(u, du2);
        a += da2;
        const bool moving_i = ui[size_t(v) * 3] != 0 || ui[size_t(v) * 3 + 1] != 0 || ui[size_t(v) * 3 + 2] != 0;
        if (moving_i && dp2 > thr2 && dot < 0) ++against;
    }
    const double s2 = double(d.k.step) * double(d.k.step);
    const double nv = double(seq.vertex_count);
    t.position = p / nv / s2;
    t.velocity = u;
    t.acceleration = a / nv / s2;
    t.moving = d.moving[i];
    t.against = against;
    t.reversal = t.moving ? double(against) / double(t.moving) : 0.0;
    t.reversal_applied = t.reversal > double(params.reversal_share);
    t.total = double(params.position_weight) * t.position + double(params.velocity_weight) * t.velocity +
        double(params.acceleration_weight) * t.acceleration +
        (t.reversal_applied ? double(params.reversal_weight) * t.reversal : 0.0);
    return t;
}

}   // namespace

CostTerms reference_cost_terms(const MeshSequence& seq, const Kinematics& k, const CostParams& params, uint32_t i,
                               uint32_t j) {
    // Rebuilds the unit velocities of every frame: O(frames x vertices) per call.
    const RefData d = prepare(seq, k, params);
    return terms(d, params, i, j);
}

CostMatrix reference_cost_matrix(const MeshSequence& seq, const CostParams& params) {
    const Kinematics k = kinematics(seq);
    const RefData d = prepare(seq, k, params);
    CostMatrix out;
    out.n = seq.frame_count;
    out.values.assign(size_t(out.n) * out.n, 0.0f);
    for (uint32_t i = 0; i < out.n; ++i)
        for (uint32_t j = 0; j < out.n; ++j)
            if (i != j) out.values[size_t(i) * out.n + j] = float(terms(d, params, i, j).total);
    return out;
}

}   // namespace motex
