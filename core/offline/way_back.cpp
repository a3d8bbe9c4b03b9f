#include "core/offline/way_back.h"

#include <algorithm>
#include <cmath>

#include "core/runtime/morph.h"
#include "core/runtime/motion_stats.h"

namespace motex {

namespace {

// Largest gap between the empirical CDFs of two sorted samples.
double ks_sorted(const std::vector<float>& a, const std::vector<float>& b) {
    if (a.empty() || b.empty()) return 1.0;
    size_t i = 0, j = 0;
    double d = 0;
    while (i < a.size() && j < b.size()) {
        const float v = std::min(a[i], b[j]);
        while (i < a.size() && a[i] <= v) ++i;
        while (j < b.size() && b[j] <= v) ++j;
        d = std::max(d, std::fabs(double(i) / double(a.size()) - double(j) / double(b.size())));
    }
    return d;
}

}   // namespace

SourceSteps sorted_source_steps(const FrameView& src) {
    SourceSteps s;
    const uint32_t nv = src.vertex_count;
    for (uint32_t f = 1; f + 1 < src.frame_count; ++f)
        s.accel.push_back(max_second_difference(src.frame(f - 1), src.frame(f), src.frame(f + 1), nv));
    for (uint32_t f = 0; f + 1 < src.frame_count; ++f)
        s.speed.push_back(mean_step_length(src.frame(f), src.frame(f + 1), nv));
    std::sort(s.accel.begin(), s.accel.end());
    std::sort(s.speed.begin(), s.speed.end());
    return s;
}

double loop_ks(const FrameView& src, const Transition& t, const SourceSteps& source) {
    if (t.landing >= t.from) return 1.0;
    const std::vector<float> mid = synthesize(src, t);
    std::vector<const float*> loop;
    for (uint32_t f = t.landing; f <= t.from; ++f) loop.push_back(src.frame(f));
    for (uint32_t k = 1; k < t.steps; ++k) loop.push_back(mid.data() + (k - 1) * src.floats_per_frame());
    const size_t c = loop.size();
    if (c < 3) return 1.0;
    const uint32_t nv = src.vertex_count;
    std::vector<float> accel(c), speed(c);
    for (size_t i = 0; i < c; ++i) {
        accel[i] = max_second_difference(loop[(i + c - 1) % c], loop[i], loop[(i + 1) % c], nv);
        speed[i] = mean_step_length(loop[i], loop[(i + 1) % c], nv);
    }
    std::sort(accel.begin(), accel.end());
    std::sort(speed.begin(), speed.end());
    return std::max(ks_sorted(source.accel, accel), ks_sorted(source.speed, speed));
}

}   // namespace motex
