#include "core/offline/walk_check.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/runtime/motion_stats.h"

namespace motex {

namespace {

uint64_t mix(uint64_t x) {   // splitmix64: a fixed stream per run, the same on every machine
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

// Whether the second half of `tokens` repeats with some period p (at least twice).
bool periodic(const std::vector<uint64_t>& tokens) {
    const size_t n = tokens.size(), start = n / 2;
    for (size_t p = 1; 2 * p <= n - start; ++p) {
        bool same = true;
        for (size_t t = start; t + p < n && same; ++t) same = tokens[t] == tokens[t + p];
        if (same) return true;
    }
    return false;
}

}   // namespace

double ks_sorted(const std::vector<float>& a, const std::vector<float>& b) {
    if (a.empty() || b.empty()) return 1.0;
    return ks_of_sorted(a, b);
}

WalkFigures simulate_walk(uint32_t n, const std::vector<Transition>& ts, const std::vector<uint8_t>& playable,
                          double leave, uint64_t frames, int runs, const StepValues* values) {
    WalkFigures w;
    std::vector<uint32_t> frames_playable;
    for (uint32_t f = 0; f < n; ++f)
        if (playable[f]) frames_playable.push_back(f);
    if (frames_playable.empty() || runs <= 0) return w;
    std::vector<std::vector<const Transition*>> at(n);
    for (const Transition& t : ts)
        if (t.from < n) at[t.from].push_back(&t);
    const uint32_t window = std::max<uint32_t>(1, n / 4);
    std::vector<uint64_t> all_visits(n, 0);
    double synth_sum = 0;
    w.surprise = std::numeric_limits<double>::max();
    for (int run = 0; run < runs; ++run) {
        uint64_t state = mix(0x57414C4Bull + uint64_t(run));   // "WALK"
        auto uniform = [&] { return double((state = mix(state)) >> 11) * 0x1.0p-53; };
        std::vector<uint64_t> visits(n, 0);
        std::vector<uint8_t> shown(n, 0);   // source frames a retrace played between its turns
        uint32_t f = frames_playable[size_t(uniform() * double(frames_playable.size()))];
        bool arrived_normally = false;
        uint64_t out = 0, synthesized = 0;
        double surprise = 0;
        std::vector<uint64_t> tokens;
        tokens.reserve(frames);
        std::vector<float> accel, speed;   // the run's per-step values (with `values`)
        while (out < frames) {
            ++visits[f];
            ++out;
            tokens.push_back(f);
            if (values) {
                accel.push_back(values->frame_accel[f]);
                speed.push_back(values->frame_speed[f]);
            }
            const bool dead_end = f + 1 >= n || !playable[f + 1];
            const auto& choices = at[f];
            if (!choices.empty() && !dead_end && arrived_normally) surprise -= std::log(std::max(leave, 1 - leave));
            if (!choices.empty() && (dead_end || (arrived_normally && uniform() < leave))) {
                double total = 0, top = 0;
                for (const Transition* t : choices) total += t->weight, top = std::max<double>(top, t->weight);
                if (total > 0) surprise -= std::log(top / total);
                double r = uniform() * total;
                const Transition* pick = choices.back();
                for (const Transition* t : choices) {
                    if (r < t->weight) {
                        pick = t;
                        break;
                    }
                    r -= t->weight;
                }
                const uint64_t s = std::min<uint64_t>(pick->steps - 1u, frames - out);
                const uint64_t id = uint64_t(pick - ts.data());
                for (uint64_t k = 0; k < s; ++k) tokens.push_back(uint64_t(n) + (id << 16) + k);
                if (values) {
                    const auto &a = values->accel[id], &v = values->speed[id];
                    speed.back() = v[0];
                    for (uint64_t k = 0; k < s; ++k) accel.push_back(a[k]), speed.push_back(v[k + 1]);
                }
                if (pick->kind == TransitionKind::Retrace)   // the judge's coverage sees them
                    for (uint64_t k = 1; k <= s; ++k)
                        if (const int64_t f = pick->retraced_frame(uint32_t(k)); f >= 0) shown[size_t(f)] = 1;
                synthesized += s;
                out += s;
                f = pick->landing;
                arrived_normally = false;
                continue;
            }
            if (dead_end) break;   // cannot happen in a graph without dead ends
            f = f + 1;
            arrived_normally = true;
        }
        w.periodic_runs += periodic(tokens);
        if (values) {
            std::sort(accel.begin(), accel.end());
            std::sort(speed.begin(), speed.end());
            const double ka = ks_sorted(values->source_accel, accel), kv = ks_sorted(values->source_speed, speed);
            const double ks = std::max(ka, kv);
            w.ks_accel_mean += ka / runs;
            w.ks_speed_mean += kv / runs;
            w.ks_mean += ks / runs;
            w.ks_max = std::max(w.ks_max, ks);
        }
        for (uint32_t g = 0; g < n; ++g) all_visits[g] += visits[g];
        uint64_t seen = 0, total = 0;
        for (uint32_t g : frames_playable) seen += visits[g] > 0 || shown[g], total += visits[g];
        w.coverage = std::min(w.coverage, double(seen) / double(frames_playable.size()));
        synth_sum += double(synthesized) / double(std::max<uint64_t>(out, 1));
        w.surprise = std::min(w.surprise, 1000.0 * surprise / double(std::max<uint64_t>(out, 1)));
        // Fair share of a stretch: its playable frames over all playable frames.
        for (uint32_t s = 0; s + window <= n; ++s) {
            uint64_t v = 0, p = 0;
            for (uint32_t g = s; g < s + window; ++g) v += visits[g], p += playable[g];
            if (p == 0 || total == 0) continue;
            const double ratio = (double(v) / double(total)) / (double(p) / double(frames_playable.size()));
            if (ratio > w.worst_stretch) w.worst_stretch = ratio, w.worst_start = s;
        }
    }
    w.synthesized_share = synth_sum / runs;
    w.rarest = frames_playable[0];
    for (uint32_t g : frames_playable)
        if (all_visits[g] < all_visits[w.rarest]) w.rarest = g;
    w.rarest_visits = double(all_visits[w.rarest]) / runs;
    if (w.surprise == std::numeric_limits<double>::max()) w.surprise = 0;
    return w;
}

}   // namespace motex
