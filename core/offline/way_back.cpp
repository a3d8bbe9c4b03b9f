#include "core/offline/way_back.h"

#include <algorithm>
#include <cmath>

#include "core/runtime/morph.h"
#include "core/runtime/motion_stats.h"
#include "core/offline/walk_check.h"

namespace motex {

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

StepValues step_values(const FrameView& src, const std::vector<Transition>& ts) {
    StepValues v;
    const SourceSteps source = sorted_source_steps(src);
    v.source_accel = source.accel;
    v.source_speed = source.speed;
    const uint32_t n = src.frame_count, nv = src.vertex_count;
    v.frame_accel.resize(n);
    v.frame_speed.resize(n);
    for (uint32_t f = 0; f < n; ++f) {
        const uint32_t c = std::clamp<uint32_t>(f, 1, n >= 3 ? n - 2 : 1);   // ends: the nearest interior frame
        v.frame_accel[f] = n >= 3 ? max_second_difference(src.frame(c - 1), src.frame(c), src.frame(c + 1), nv) : 0.0f;
        v.frame_speed[f] = mean_step_length(src.frame(f), src.frame(f + 1 < n ? f + 1 : f), nv);
    }
    for (const Transition& t : ts) {
        const std::vector<float> mid = synthesize(src, t);
        std::vector<const float*> chain{src.frame(t.from)};
        for (uint32_t k = 1; k < t.steps; ++k) chain.push_back(mid.data() + (k - 1) * src.floats_per_frame());
        chain.push_back(src.frame(t.landing));
        std::vector<float> accel, speed;
        for (size_t k = 0; k + 1 < chain.size(); ++k) speed.push_back(mean_step_length(chain[k], chain[k + 1], nv));
        for (size_t k = 1; k + 1 < chain.size(); ++k)
            accel.push_back(max_second_difference(chain[k - 1], chain[k], chain[k + 1], nv));
        v.accel.push_back(std::move(accel));
        v.speed.push_back(std::move(speed));
    }
    return v;
}

}   // namespace motex
