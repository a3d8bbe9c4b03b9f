// Kinematics of a mesh sequence (velocity, acceleration, RMS step): the inputs of the cost
// matrix. See the definition at the top of cost_matrix.h.
#include <cmath>
#include <cstring>

#include "core/offline/cost_matrix.h"
#include "core/format/error.h"

namespace motex {

namespace detail {

void frame_kinematics(const MeshSequence& seq, uint32_t f, uint32_t v0, uint32_t v1, float* velocity,
                      float* acceleration) {
    const uint32_t n = seq.frame_count;
    const size_t o = size_t(v0) * 3, m = size_t(v1 - v0) * 3;
    if (n < 2) {
        std::memset(velocity, 0, m * sizeof(float));
        std::memset(acceleration, 0, m * sizeof(float));
        return;
    }
    if (f == 0 || f == n - 1) {
        const float* lo = seq.frame(f == 0 ? 0 : n - 2) + o;
        const float* hi = seq.frame(f == 0 ? 1 : n - 1) + o;
        for (size_t c = 0; c < m; ++c) velocity[c] = hi[c] - lo[c];
    } else {
        const float* lo = seq.frame(f - 1) + o;
        const float* hi = seq.frame(f + 1) + o;
        for (size_t c = 0; c < m; ++c) velocity[c] = (hi[c] - lo[c]) * 0.5f;
    }
    if (n == 2) {
        std::memset(acceleration, 0, m * sizeof(float));
        return;
    }
    const uint32_t g = f == 0 ? 1 : (f == n - 1 ? n - 2 : f);
    const float* lo = seq.frame(g - 1) + o;
    const float* mid = seq.frame(g) + o;
    const float* hi = seq.frame(g + 1) + o;
    for (size_t c = 0; c < m; ++c) acceleration[c] = (hi[c] - mid[c]) - (mid[c] - lo[c]);
}

double step_sum(const MeshSequence& seq, uint32_t f) {
    const float* a = seq.frame(f);
    const float* b = seq.frame(f + 1);
    const size_t m = seq.floats_per_frame();
    // Eight independent partial sums (vectorizable); the order is fixed, so every caller
    // gets the same bits.
    double part[8] = {};
    size_t c = 0;
    for (; c + 8 <= m; c += 8)
        for (int k = 0; k < 8; ++k) {
            const double d = double(b[c + k]) - double(a[c + k]);
            part[k] += d * d;
        }
    for (int k = 0; c < m; ++c, ++k) {
        const double d = double(b[c]) - double(a[c]);
        part[k] += d * d;
    }
    return ((part[0] + part[1]) + (part[2] + part[3])) + ((part[4] + part[5]) + (part[6] + part[7]));
}

float step_from_sum(const MeshSequence& seq, double sum) {
    double step = 0;
    if (seq.frame_count >= 2 && seq.vertex_count > 0)
        step = std::sqrt(sum / (double(seq.frame_count - 1) * double(seq.vertex_count)));
    if (!(step > 0) && !seq.positions.empty()) step = 1e-6 * double(bounds(seq).diagonal());
    if (!(step > 0) || !std::isfinite(step)) step = 1.0;
    float s = float(step);
    if (!(s > 0)) s = 1.0f;   // double -> float underflow
    return s;
}

bool unit_velocity(const float v[3], float threshold, float u[3]) {
    const float len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (len > threshold) {
        const float inv = 1.0f / len;
        u[0] = v[0] * inv;
        u[1] = v[1] * inv;
        u[2] = v[2] * inv;
        return true;
    }
    u[0] = u[1] = u[2] = 0.0f;
    return false;
}

}   // namespace detail

float kinematic_step(const MeshSequence& seq) {
    const uint32_t n = seq.frame_count;
    if (seq.positions.size() != size_t(n) * seq.floats_per_frame())
        throw InputError(seq.name, "", "position buffer size does not match frames x vertices");
    double sum = 0;
    for (uint32_t f = 0; f + 1 < n; ++f) sum += detail::step_sum(seq, f);
    return detail::step_from_sum(seq, sum);
}

Kinematics kinematics(const MeshSequence& seq) {
    Kinematics k;
    k.frame_count = seq.frame_count;
    k.vertex_count = seq.vertex_count;
    k.step = kinematic_step(seq);
    k.velocity.resize(seq.positions.size());
    k.acceleration.resize(seq.positions.size());
    const size_t m = seq.floats_per_frame();
    for (uint32_t f = 0; f < seq.frame_count; ++f)
        detail::frame_kinematics(seq, f, 0, seq.vertex_count, k.velocity.data() + f * m, k.acceleration.data() + f * m);
    return k;
}

}   // namespace motex
