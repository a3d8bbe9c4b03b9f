#include "core/runtime/frame_terms.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

// Built with -ffp-contract=off (core/CMakeLists.txt): the weights are part of the determinism
// contract, so no build may fuse their multiply-adds differently.

namespace motex {

namespace {

// Terms in double while they are merged; rounded to float once, at the end.
struct Raw {
    uint32_t frame[FrameTerms::kMax];
    double weight[FrameTerms::kMax];
    int count = 0;
    void add(uint32_t f, double w) {
        for (int i = 0; i < count; ++i)
            if (frame[i] == f) {
                weight[i] += w;
                return;
            }
        frame[count] = f;
        weight[count] = w;
        ++count;
    }
};

FrameTerms finish(Raw& r) {
    // Ascending frames (at most four: insertion sort).
    for (int i = 1; i < r.count; ++i)
        for (int j = i; j > 0 && r.frame[j - 1] > r.frame[j]; --j) {
            std::swap(r.frame[j - 1], r.frame[j]);
            std::swap(r.weight[j - 1], r.weight[j]);
        }
    FrameTerms out;
    for (int i = 0; i < r.count; ++i) {
        const float w = float(r.weight[i]);
        if (w != 0.0f) out.term[out.count++] = {r.frame[i], w};
    }
    if (out.count == 1) {
        out.term[0].weight = 1.0f;   // the weights sum to 1: one frame is that frame
        return out;
    }
    // Rounding each weight to float leaves their sum off 1 by up to an ulp of the largest (a long
    // spline's tangent weights reach ~0.15 x steps): a frame far from the origin would shift by
    // that times its distance. The smallest weight takes up the difference: its ulp is the finest.
    int smallest = 0;
    double sum = 0;
    for (int i = 0; i < out.count; ++i) {
        sum += double(out.term[size_t(i)].weight);
        if (std::fabs(out.term[size_t(i)].weight) < std::fabs(out.term[size_t(smallest)].weight)) smallest = i;
    }
    FrameTerm& s = out.term[size_t(smallest)];
    s.weight = float(double(s.weight) + (1.0 - sum));
    if (s.weight == 0.0f) {   // absorbed entirely (not seen in practice): drop it, keep the order
        for (int i = smallest; i + 1 < out.count; ++i) out.term[size_t(i)] = out.term[size_t(i) + 1];
        out.term[size_t(--out.count)] = {};
    }
    return out;
}

// a x_from + b v_from, with v_from = p[from] - p[from-1], the step the viewer saw arrive
// (p[1] - p[0] when leaving frame 0).
void add_start(Raw& r, const Transition& t, double a, double b) {
    if (t.from > 0) {
        r.add(t.from, a + b);
        r.add(t.from - 1, -b);
    } else {
        r.add(0, a - b);
        r.add(1, b);
    }
}

// a x_landing + b v_landing, with v_landing = p[landing+1] - p[landing], the step after
// (p[landing] - p[landing-1] when landing on the last frame).
void add_end(Raw& r, const Transition& t, uint32_t frame_count, double a, double b) {
    if (t.landing + 1 < frame_count) {
        r.add(t.landing, a - b);
        r.add(t.landing + 1, b);
    } else {
        r.add(t.landing, a + b);
        r.add(t.landing - 1, -b);
    }
}

// The source path at source time base + offset: frames i and i + 1 interpolated, i the segment
// it falls in (the first or last segment extended past the clip's ends).
void add_path(Raw& r, uint32_t frame_count, uint32_t base, double offset) {
    const double whole = std::floor(offset);
    const int64_t i = std::clamp<int64_t>(int64_t(base) + int64_t(whole), 0, int64_t(frame_count) - 2);
    const double w = double(int64_t(base) - i) + offset;   // tau - i, exact for the whole part
    r.add(uint32_t(i), 1 - w);
    r.add(uint32_t(i + 1), w);
}

}   // namespace

FrameTerms terms_of(uint32_t frame_count, const Transition& t, uint16_t step) {
    if (step > t.steps)
        throw std::out_of_range("step " + std::to_string(step) + " of a transition of " + std::to_string(t.steps) +
                                " steps");
    if (step == 0) return FrameTerms::source(t.from);
    if (step == t.steps) return FrameTerms::source(t.landing);
    const double T = t.steps, u = double(step) / T, u2 = u * u, u3 = u2 * u;
    Raw r;
    switch (t.kind) {
        case TransitionKind::Blend: {
            const double w = u2 * (3 - 2 * u);   // smoothstep
            r.add(t.from + step, 1 - w);
            r.add(t.landing + step - t.steps, w);
            break;
        }
        case TransitionKind::Spline: {
            // Hermite basis; the tangents are per step, so scaled by the steps they span.
            const double h00 = 2 * u3 - 3 * u2 + 1, h10 = (u3 - 2 * u2 + u) * T;
            const double h01 = -2 * u3 + 3 * u2, h11 = (u3 - u2) * T;
            add_start(r, t, h00, h10);
            add_end(r, t, frame_count, h01, h11);
            break;
        }
        case TransitionKind::Braked: {
            const uint32_t brake = t.braking_steps();
            if (step <= brake) {   // x_from + g v_from, g' slowing evenly from 1 to 0
                const double k = step;
                add_start(r, t, 1, k - k * k / (2.0 * brake));
                break;
            }
            // From rest at x_from + brake/2 v_from (zero tangent) to (x_landing, v_landing).
            const double T2 = t.steps - brake, v = double(step - brake) / T2, v2 = v * v, v3 = v2 * v;
            const double h00 = 2 * v3 - 3 * v2 + 1, h01 = -2 * v3 + 3 * v2, h11 = (v3 - v2) * T2;
            add_start(r, t, h00, h00 * brake / 2.0);
            add_end(r, t, frame_count, h01, h11);
            break;
        }
        case TransitionKind::Retrace: {
            // tau' slows evenly from +1 to -1 over the first turn (back at `from`), stays -1 for
            // from - landing steps, rises evenly from -1 to +1 over the second (at `landing`).
            const uint32_t turn = t.turn_steps();
            if (turn == 0) throw std::out_of_range("a retrace needs landing < from and an even remainder of steps");
            const uint32_t back = t.from - t.landing;
            const double D = turn;
            if (step <= turn) {
                const double k = step;
                add_path(r, frame_count, t.from, k - k * k / D);
            } else if (step < turn + back) {
                r.add(uint32_t(t.retraced_frame(step)), 1.0);
            } else {
                const double j = t.steps - step;
                add_path(r, frame_count, t.landing, j * j / D - j);
            }
            break;
        }
        case TransitionKind::Cut: throw std::out_of_range("a cut has no synthesized step");
    }
    return finish(r);
}

void apply(const FrameView& src, const FrameTerms& terms, float* out) {
    const size_t m = src.floats_per_frame();
    const float* p[FrameTerms::kMax];
    double w[FrameTerms::kMax];
    for (int j = 0; j < terms.count; ++j) {
        p[j] = src.frame(terms.term[size_t(j)].frame);
        w[j] = terms.term[size_t(j)].weight;
    }
    // One loop per count, so that each vectorizes; the sum runs over the terms in order.
    switch (terms.count) {
        case 1:
            if (w[0] == 1.0) {
                std::memcpy(out, p[0], m * sizeof(float));
            } else {
                for (size_t i = 0; i < m; ++i) out[i] = float(w[0] * p[0][i]);
            }
            return;
        case 2:
            for (size_t i = 0; i < m; ++i) out[i] = float(w[0] * p[0][i] + w[1] * p[1][i]);
            return;
        case 3:
            for (size_t i = 0; i < m; ++i) out[i] = float(w[0] * p[0][i] + w[1] * p[1][i] + w[2] * p[2][i]);
            return;
        case 4:
            for (size_t i = 0; i < m; ++i)
                out[i] = float(w[0] * p[0][i] + w[1] * p[1][i] + w[2] * p[2][i] + w[3] * p[3][i]);
            return;
        default: throw std::invalid_argument("frame terms: count " + std::to_string(terms.count) + " is not 1 .. 4");
    }
}

}   // namespace motex
