#include "server/frame_weights.h"

#include <algorithm>
#include <stdexcept>

namespace motex::server {

FrameTerms fallback_terms(uint32_t n, const Transition& t, uint16_t step) {
    // TODO(w-core): remove (core/frame_terms.cpp's terms_of is the definition).
    struct Acc { uint32_t frame; double w; };
    Acc acc[6];
    int k = 0;
    auto add = [&](uint32_t f, double w) {
        for (int i = 0; i < k; ++i)
            if (acc[i].frame == f) {
                acc[i].w += w;
                return;
            }
        acc[k++] = {f, w};
    };
    const double T = t.steps;
    if (t.kind == TransitionKind::Blend) {
        const double s = step / T, w = s * s * (3 - 2 * s);
        add(t.from + step, 1 - w);
        add(t.landing - t.steps + step, w);
    } else {
        // Spline: h00 p[from] + h10 v0 + h01 p[landing] + h11 v1 (core/morph.cpp synthesize).
        const double u = step / T, u2 = u * u, u3 = u2 * u;
        const double h00 = 2 * u3 - 3 * u2 + 1, h10 = (u3 - 2 * u2 + u) * T;
        const double h01 = -2 * u3 + 3 * u2, h11 = (u3 - u2) * T;
        add(t.from, h00);
        if (t.from == 0) {   // v0 = p[1] - p[0]
            add(1, h10);
            add(0, -h10);
        } else {             // v0 = p[from] - p[from-1]
            add(t.from, h10);
            add(t.from - 1, -h10);
        }
        add(t.landing, h01);
        if (t.landing + 1 >= n) {   // v1 = p[landing] - p[landing-1]
            add(t.landing, h11);
            add(t.landing - 1, -h11);
        } else {                    // v1 = p[landing+1] - p[landing]
            add(t.landing + 1, h11);
            add(t.landing, -h11);
        }
    }
    std::sort(acc, acc + k, [](const Acc& a, const Acc& b) { return a.frame < b.frame; });
    FrameTerms out;
    for (int i = 0; i < k; ++i) {
        if (acc[i].w == 0) continue;
        if (out.count == FrameTerms::kMax) throw std::logic_error("a transition step with more than 4 terms");
        out.term[out.count++] = {acc[i].frame, float(acc[i].w)};
    }
    return out;
}

proto::WeightTerms wire_terms(const PlayedFrame& f, uint32_t frame_count) {
    FrameTerms terms = f.terms;
    if (terms.count == 0) {   // TODO(w-core): remove this fallback once the player fills terms
        terms = f.source_frame != kNoFrame ? FrameTerms::source(f.source_frame)
                                           : fallback_terms(frame_count, f.transition, f.step);
    }
    proto::WeightTerms out;
    out.count = terms.count;
    for (int i = 0; i < terms.count; ++i) out.term[i] = {terms.term[size_t(i)].frame, terms.term[size_t(i)].weight};
    return out;
}

}  // namespace motex::server
