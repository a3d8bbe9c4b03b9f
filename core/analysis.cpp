#include "core/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/motion_stats.h"
#include "core/player.h"

namespace motex {

namespace {

// Smallest period that the second half of `tokens` repeats at least twice, 0 if none.
uint64_t fixed_period(const std::vector<uint64_t>& tokens) {
    const size_t n = tokens.size(), start = n / 2;
    for (size_t p = 1; 2 * p <= (n - start); ++p) {
        bool periodic = true;
        for (size_t t = start; t + p < n && periodic; ++t) periodic = tokens[t] == tokens[t + p];
        if (periodic) return p;
    }
    return 0;
}

// Accumulates the per-step figures over a stream of frames.
class Meter {
public:
    Meter(uint32_t vertex_count, float moving_speed)
        : nv_(vertex_count), moving_(moving_speed), ring_(3, std::vector<float>(size_t(vertex_count) * 3)) {}
    void push(const float* x, QualityReport& r) {
        std::memcpy(ring_[count_ % 3].data(), x, ring_[0].size() * sizeof(float));
        for (size_t i = 0; i < ring_[0].size(); ++i) r.finite &= std::isfinite(x[i]);
        if (++count_ >= 3) {
            const float* a = ring_[(count_ - 3) % 3].data();
            const float* b = ring_[(count_ - 2) % 3].data();
            const float* c = ring_[(count_ - 1) % 3].data();
            r.output_max_accel = std::max<double>(r.output_max_accel, max_second_difference(a, b, c, nv_));
            r.output_flips = std::max<double>(r.output_flips, flip_share(a, b, c, nv_, moving_));
        }
    }

private:
    uint32_t nv_;
    float moving_;
    std::vector<std::vector<float>> ring_;
    uint64_t count_ = 0;
};

QualityReport with_source(const MotionTexture& tex, uint64_t frames, MotionStats& stats) {
    FrameView src{tex.positions().data(), tex.frame_count(), tex.vertex_count()};
    stats = source_stats(src);
    QualityReport r;
    r.frames = frames;
    r.source_max_accel = stats.max_accel;
    r.source_flips = stats.max_flip_share;
    return r;
}

void finish(QualityReport& r, const std::vector<uint8_t>& used, const std::vector<uint64_t>& tokens) {
    r.source_frames_used = uint32_t(std::count(used.begin(), used.end(), 1));
    r.coverage = used.empty() ? 0 : double(r.source_frames_used) / double(used.size());
    r.accel_ratio = r.source_max_accel > 0 ? r.output_max_accel / r.source_max_accel : 0;
    r.period = fixed_period(tokens);
}

}  // namespace

QualityReport analyze_playback(std::shared_ptr<const MotionTexture> texture, uint64_t seed, uint64_t frames) {
    const MotionTexture& tex = *texture;
    MotionStats stats;
    QualityReport r = with_source(tex, frames, stats);
    r.seed = seed;
    Meter meter(tex.vertex_count(), stats.moving_speed);
    std::vector<uint8_t> used(tex.frame_count(), 0);
    std::vector<uint64_t> tokens;
    tokens.reserve(frames);
    Player player(texture, std::make_shared<MorphCache>(), seed);
    for (uint64_t i = 0; i < frames; ++i) {
        const PlayedFrame& f = player.next();
        meter.push(f.positions, r);
        if (f.transition_start) ++r.transitions;
        if (f.source_frame != kNoFrame) {
            used[f.source_frame] = 1;
            tokens.push_back(f.source_frame);
        } else {
            ++r.synthesized_frames;
            const Transition& t = f.transition;
            tokens.push_back((1ull << 63) | (uint64_t(t.from) << 40) | (uint64_t(t.landing) << 16) | f.step);
        }
    }
    finish(r, used, tokens);
    return r;
}

QualityReport analyze_loop(const MotionTexture& tex, uint64_t frames) {
    MotionStats stats;
    QualityReport r = with_source(tex, frames, stats);
    Meter meter(tex.vertex_count(), stats.moving_speed);
    std::vector<uint8_t> used(tex.frame_count(), 0);
    std::vector<uint64_t> tokens;
    for (uint64_t i = 0; i < frames; ++i) {
        uint32_t f = uint32_t(i % tex.frame_count());
        meter.push(tex.frame(f), r);
        used[f] = 1;
        tokens.push_back(f);
    }
    finish(r, used, tokens);
    return r;
}

nlohmann::json to_json(const QualityReport& r) {
    return {{"seed", r.seed},
            {"frames", r.frames},
            {"accel", {{"source", r.source_max_accel}, {"output", r.output_max_accel}, {"ratio", r.accel_ratio}}},
            {"flips", {{"source", r.source_flips}, {"output", r.output_flips}, {"excess", r.output_flips - r.source_flips}}},
            {"coverage", r.coverage},
            {"source_frames_used", r.source_frames_used},
            {"fixed_period", r.period},
            {"finite", r.finite},
            {"transitions", r.transitions},
            {"synthesized_frames", r.synthesized_frames}};
}

}  // namespace motex
