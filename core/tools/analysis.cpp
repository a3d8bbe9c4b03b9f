#include "core/tools/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "core/runtime/motion_stats.h"
#include "core/runtime/player.h"

namespace motex {

double ks_statistic(std::vector<double> a, std::vector<double> b) {
    if (a.empty() || b.empty()) return a.empty() && b.empty() ? 0.0 : 1.0;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    return ks_of_sorted(a, b);
}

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

// Per-step series of a stream of frames (source or output).
struct Series {
    std::vector<double> accel, speed;   // per triple, per step
    double max_accel = 0, max_reversal = 0;
    bool finite = true;
};

class Meter {
public:
    Meter(uint32_t vertex_count, float moving)
        : nv_(vertex_count), moving_(moving), ring_(3, std::vector<float>(size_t(vertex_count) * 3)) {}
    void push(const float* x) {
        std::memcpy(ring_[count_ % 3].data(), x, ring_[0].size() * sizeof(float));
        for (size_t i = 0; i < ring_[0].size(); ++i) s.finite &= std::isfinite(x[i]);
        ++count_;
        if (count_ >= 2) s.speed.push_back(mean_step_length(at(2), at(1), nv_));
        if (count_ >= 3) {
            const float acc = max_second_difference(at(3), at(2), at(1), nv_);
            s.accel.push_back(acc);
            s.max_accel = std::max<double>(s.max_accel, acc);
            s.max_reversal = std::max<double>(s.max_reversal, reversal_share(at(3), at(2), at(1), nv_, moving_));
        }
    }
    Series s;

private:
    const float* at(uint64_t back) const { return ring_[(count_ - back) % 3].data(); }
    uint32_t nv_;
    float moving_;
    std::vector<std::vector<float>> ring_;
    uint64_t count_ = 0;
};

struct Source {
    FrameView view;
    MotionStats stats;
    bool loop = false;
    float moving = 0, match = 0;   // thresholds from the diagonal
    Series series;
};

Source measure_source(const MotionTexture& tex) {
    Source s;
    s.view = FrameView{tex.positions().data(), tex.frame_count(), tex.vertex_count()};
    s.stats = source_stats(s.view);
    s.loop = plays_as_loop(s.view);
    s.moving = kReversalMovingOfDiagonal * s.stats.diagonal;
    s.match = kCoverageOfDiagonal * s.stats.diagonal;
    Meter m(tex.vertex_count(), s.moving);
    const uint32_t n = tex.frame_count();
    for (uint32_t f = 0; f < n; ++f) m.push(tex.frame(f));
    if (s.loop && n >= 2) {   // the wrap is a step: n steps and n triples
        m.push(tex.frame(0));
        m.push(tex.frame(1));
        m.s.speed.pop_back();   // 0 -> 1 counted twice
    }
    s.series = std::move(m.s);
    return s;
}

double mean(const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x;
    return v.empty() ? 0.0 : sum / double(v.size());
}

// Marks the source frames `x` matches within RMS distance `match` (early exit per frame).
void mark_matches(const Source& src, const float* x, std::vector<uint8_t>& used) {
    const uint32_t nv = src.view.vertex_count;
    const double limit = double(src.match) * src.match * nv;
    for (uint32_t f = 0; f < src.view.frame_count; ++f) {
        if (used[f]) continue;
        const float* y = src.view.frame(f);
        double sum = 0;
        uint32_t i = 0;
        for (; i < 3 * nv && sum <= limit; ++i) sum += double(x[i] - y[i]) * double(x[i] - y[i]);
        if (i == 3 * nv && sum <= limit) used[f] = 1;
    }
}

QualityReport finish(const Source& src, Series out, const std::vector<uint8_t>& used,
                     const std::vector<uint64_t>& tokens, uint64_t frames) {
    QualityReport r;
    r.frames = frames;
    r.source_loop = src.loop;
    r.source_max_accel = src.series.max_accel;
    r.output_max_accel = out.max_accel;
    r.accel_ratio = r.source_max_accel > 0 ? r.output_max_accel / r.source_max_accel : 0;
    r.source_flips = src.series.max_reversal;
    r.output_flips = out.max_reversal;
    r.source_frames_used = uint32_t(std::count(used.begin(), used.end(), 1));
    r.coverage = used.empty() ? 0 : double(r.source_frames_used) / double(used.size());
    r.source_speed = mean(src.series.speed);
    r.output_speed = mean(out.speed);
    r.speed_ratio = r.source_speed > 0 ? r.output_speed / r.source_speed : 0;
    r.ks_accel = ks_statistic(src.series.accel, out.accel);
    r.ks_speed = ks_statistic(src.series.speed, out.speed);
    r.finite = out.finite;
    r.period = fixed_period(tokens);
    return r;
}

}   // namespace

QualityReport analyze_playback(std::shared_ptr<const MotionTexture> texture, uint64_t seed, uint64_t frames,
                               const std::function<void(uint64_t, uint64_t)>& progress) {
    const MotionTexture& tex = *texture;
    const Source src = measure_source(tex);
    Meter meter(tex.vertex_count(), src.moving);
    std::vector<uint8_t> used(tex.frame_count(), 0);
    std::vector<uint64_t> tokens, visits(tex.frame_count(), 0);
    tokens.reserve(frames);
    uint64_t transitions = 0, synthesized = 0;
    Player player(texture, std::make_shared<MorphCache>(), seed);
    for (uint64_t i = 0; i < frames; ++i) {
        if (progress && i % 256 == 0) progress(i, frames);
        const PlayedFrame& f = player.next();
        meter.push(f.positions);
        if (f.transition_start) ++transitions;
        if (f.source_frame != kNoFrame) {
            if (!used[f.source_frame]) mark_matches(src, f.positions, used);   // and its near-duplicates
            used[f.source_frame] = 1;
            ++visits[f.source_frame];
            tokens.push_back(f.source_frame);
        } else {
            ++synthesized;
            mark_matches(src, f.positions, used);
            const Transition& t = f.transition;
            tokens.push_back((1ull << 63) | (uint64_t(t.from) << 40) | (uint64_t(t.landing) << 16) | f.step);
        }
    }
    QualityReport r = finish(src, std::move(meter.s), used, tokens, frames);
    r.seed = seed;
    r.transitions = transitions;
    r.synthesized_frames = synthesized;
    r.synthesized_share = frames ? double(synthesized) / double(frames) : 0;
    const uint32_t n = tex.frame_count(), window = std::max<uint32_t>(1, n / 4);
    uint64_t total = 0;
    for (uint64_t v : visits) total += v;
    for (uint32_t s = 0; s + window <= n && total > 0; ++s) {
        uint64_t v = 0;
        for (uint32_t g = s; g < s + window; ++g) v += visits[g];
        r.worst_stretch = std::max(r.worst_stretch, (double(v) / double(total)) / (double(window) / double(n)));
    }
    return r;
}

QualityReport analyze_loop(const MotionTexture& tex, uint64_t frames) {
    const Source src = measure_source(tex);
    Meter meter(tex.vertex_count(), src.moving);
    std::vector<uint8_t> used(tex.frame_count(), 0);
    std::vector<uint64_t> tokens;
    for (uint64_t i = 0; i < frames; ++i) {
        uint32_t f = uint32_t(i % tex.frame_count());
        meter.push(tex.frame(f));
        used[f] = 1;
        tokens.push_back(f);
    }
    return finish(src, std::move(meter.s), used, tokens, frames);
}

std::string way_back_summary(const nlohmann::json& metadata) {
    const auto st = metadata.value("stats", nlohmann::json::object());
    if (st.value("loop", false)) return "loop: the last frame wraps to frame 0";
    if (!st.contains("way_back") || !st["way_back"].is_array()) return "";
    std::string out = "way back from the last frame:";
    for (const auto& w : st["way_back"])
        out += " to frame " + std::to_string(w.value("landing", 0u)) + " in " + std::to_string(w.value("steps", 0u)) +
            " steps (" + w.value("kind", std::string("?")) + "),";
    if (out.back() == ',') out.pop_back();
    const auto walk = st.value("walk", nlohmann::json::object());
    char buf[160];
    std::snprintf(buf, sizeof buf, "; walk: leave probability %.2f, %.0f%% synthesized",
                  walk.value("leave_probability", 0.0), 100 * walk.value("synthesized_share", 0.0));
    return out + buf;
}

nlohmann::json to_json(const QualityReport& r) {
    return {{"seed", r.seed},
            {"frames", r.frames},
            {"source_loop", r.source_loop},
            {"accel", {{"source", r.source_max_accel}, {"output", r.output_max_accel}, {"ratio", r.accel_ratio}}},
            {"flips",
             {{"source", r.source_flips},
              {"output", r.output_flips},
              {"excess", r.output_flips - r.source_flips},
              {"moving_threshold_of_diagonal", 1e-4}}},
            {"coverage", r.coverage},
            {"source_frames_used", r.source_frames_used},
            {"speed", {{"source", r.source_speed}, {"output", r.output_speed}, {"ratio", r.speed_ratio}}},
            {"synthesized_share", r.synthesized_share},
            {"ks", {{"accel", r.ks_accel}, {"speed", r.ks_speed}}},
            {"fixed_period", r.period},
            {"worst_stretch", r.worst_stretch},
            {"finite", r.finite},
            {"transitions", r.transitions},
            {"synthesized_frames", r.synthesized_frames}};
}

}   // namespace motex
