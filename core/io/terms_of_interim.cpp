// INTERIM (w-glb): see terms_of_interim.h. Follows issue 12's spec and synthesize() in
// core/morph.cpp: the same float Hermite / smoothstep coefficients.
#include "core/io/terms_of_interim.h"

#include <algorithm>
#include <stdexcept>

namespace motex {

namespace {

struct TermsBuilder {
    FrameTerm t[8];
    int n = 0;
    void add(uint32_t frame, float w) {
        for (int i = 0; i < n; ++i)
            if (t[i].frame == frame) {
                t[i].weight += w;
                return;
            }
        t[n++] = {frame, w};
    }
    FrameTerms done() {
        std::sort(t, t + n, [](const FrameTerm& a, const FrameTerm& b) { return a.frame < b.frame; });
        FrameTerms out;
        for (int i = 0; i < n; ++i)
            if (t[i].weight != 0) {
                if (out.count == FrameTerms::kMax) throw std::logic_error("terms_of: more than four frames");
                out.term[out.count++] = t[i];
            }
        return out;
    }
};

}  // namespace

FrameTerms terms_of(uint32_t frame_count, const Transition& t, uint16_t step) {
    if (step == 0 || step >= t.steps) throw std::logic_error("terms_of: step out of range");
    const uint32_t T = t.steps, k = step;
    TermsBuilder b;
    if (t.kind == TransitionKind::Blend) {
        const float s = float(k) / float(T), w = s * s * (3 - 2 * s);   // smoothstep
        b.add(t.from + k, 1 - w);
        b.add(t.landing - T + k, w);
        return b.done();
    }
    // Spline: h00 p[from] + h10 v0 + h01 p[landing] + h11 v1 (core/morph.cpp).
    const float u = float(k) / float(T), u2 = u * u, u3 = u2 * u;
    const float h00 = 2 * u3 - 3 * u2 + 1, h10 = (u3 - 2 * u2 + u) * float(T);
    const float h01 = -2 * u3 + 3 * u2, h11 = (u3 - u2) * float(T);
    b.add(t.from, h00);
    b.add(t.landing, h01);
    // v0 = p[from] - p[from - 1] (from == 0: p[1] - p[0])
    const uint32_t a0 = t.from == 0 ? 1 : t.from, a1 = t.from == 0 ? 0 : t.from - 1;
    b.add(a0, h10);
    b.add(a1, -h10);
    // v1 = p[landing + 1] - p[landing] (landing == last: p[landing] - p[landing - 1])
    const bool last = t.landing + 1 >= frame_count;
    const uint32_t c0 = last ? t.landing : t.landing + 1, c1 = last ? t.landing - 1 : t.landing;
    b.add(c0, h11);
    b.add(c1, -h11);
    return b.done();
}

}  // namespace motex
