// Tuning a transition graph's weights on its simulated walk: balance_weights (coverage by the
// stationary distribution) and tune_walk (leave probability, randomness, attractors).
#include "core/offline/walk_tuning.h"

#include <algorithm>
#include <cmath>

#include "core/offline/way_back.h"

namespace motex {

namespace detail {
void sort_transitions(std::vector<Transition>& ts) {
    std::sort(ts.begin(), ts.end(), [](const Transition& a, const Transition& b) {
        if (a.from != b.from) return a.from < b.from;
        if (a.landing != b.landing) return a.landing < b.landing;
        return a.steps != b.steps ? a.steps < b.steps : a.kind < b.kind;
    });
}
}   // namespace detail

void balance_weights(uint32_t n, std::vector<Transition>& ts, const std::vector<uint8_t>& playable,
                     float leave_probability) {
    if (ts.empty() || n < 2) return;
    detail::sort_transitions(ts);
    std::vector<std::pair<size_t, size_t>> at(n, {0, 0});   // choices of each frame: [first, last)
    for (size_t i = 0; i < ts.size();) {
        size_t j = i;
        while (j < ts.size() && ts[j].from == ts[i].from) ++j;
        at[ts[i].from] = {i, j};
        i = j;
    }
    std::vector<double> pi(n), next(n);
    uint32_t count = 0;
    for (uint32_t f = 0; f < n; ++f) count += playable[f];
    if (count == 0) return;
    for (int round = 0; round < 12; ++round) {
        // Stationary distribution of the lazy chain (same fixed point, converges on loops too).
        for (uint32_t f = 0; f < n; ++f) pi[f] = playable[f] ? 1.0 / count : 0.0;
        for (int it = 0; it < 400; ++it) {
            std::fill(next.begin(), next.end(), 0.0);
            for (uint32_t f = 0; f < n; ++f) {
                if (pi[f] == 0) continue;
                next[f] += 0.5 * pi[f];
                const double m = 0.5 * pi[f];
                const auto [b, e] = at[f];
                const bool dead_end = f + 1 >= n || !playable[f + 1];
                const double leave = b == e ? 0.0 : dead_end ? 1.0 : leave_probability;
                if (leave < 1.0) next[f + 1] += m * (1.0 - leave);
                double total = 0;
                for (size_t k = b; k < e; ++k) total += ts[k].weight;
                for (size_t k = b; k < e; ++k) next[ts[k].landing] += m * leave * ts[k].weight / total;
            }
            pi.swap(next);
        }
        // Choices that land on rarely visited frames gain weight, within 20x of each other.
        const double mean = 1.0 / count;
        for (uint32_t f = 0; f < n; ++f) {
            const auto [b, e] = at[f];
            if (e - b < 2) continue;
            double hi = 0;
            for (size_t k = b; k < e; ++k) {
                ts[k].weight = float(ts[k].weight * std::sqrt(mean / std::max(pi[ts[k].landing], 1e-12)));
                hi = std::max<double>(hi, ts[k].weight);
            }
            for (size_t k = b; k < e; ++k) ts[k].weight = float(std::max<double>(ts[k].weight / hi, 0.05));
        }
    }
}

namespace detail {

namespace {

float spacing_of(uint32_t n, const TransitionParams& params) {
    return params.spacing > 0 ? params.spacing : std::max(2.0f, float(n) / 12.0f);
}

}   // namespace

void tune_walk(const FrameView& src, TransitionGraph& g, const TransitionParams& params) {
    const uint32_t n = src.frame_count;
    // Values for the KS estimate, aligned with the order every balance_weights leaves.
    sort_transitions(g.transitions);
    const StepValues values = step_values(src, g.transitions);
    constexpr uint64_t kFrames = 2000;
    constexpr int kRuns = 12;
    // Loops play well as they are; one-shots need their way back, which is already synthesized.
    const double target = g.loop ? 0.08 : 0.2;
    const bool automatic = !(params.leave_probability > 0);
    // Estimated KS distances closer than this are the same: 12 runs' noise (a search finer than
    // it fits the simulation's random streams, not the walk).
    constexpr double kKsNoise = 0.01;
    double leave = automatic ? 0.5 : params.leave_probability;
    std::vector<Transition> initial = g.transitions;   // each balance starts from the cost weights
    balance_weights(n, g.transitions, g.playable, float(leave));
    g.walk = simulate_walk(n, g.transitions, g.playable, leave, kFrames, kRuns, &values);
    if (automatic) {
        // The leave probability whose walk has the smallest estimated KS distances (where they
        // differ by more than the estimate's noise), else the least synthesized share (the
        // largest within the target), that keeps the walk random enough never to settle into a
        // fixed period.
        constexpr double kMinSurprise = 12;   // -ln P per 1,000 frames: a repeat is ~e^-12 likely
        constexpr double kKsSafe = 0.15;
        double best = leave;
        WalkFigures best_walk = g.walk;
        for (double p : {0.35, 0.25, 0.18, 0.12, 0.08, 0.05}) {
            if (best_walk.synthesized_share <= target && best_walk.ks_mean <= kKsSafe) break;
            g.transitions = initial;
            balance_weights(n, g.transitions, g.playable, float(p));
            const WalkFigures w = simulate_walk(n, g.transitions, g.playable, p, kFrames, kRuns, &values);
            if (w.surprise < kMinSurprise && w.surprise < best_walk.surprise) continue;
            const bool closer = w.ks_mean < best_walk.ks_mean - kKsNoise;
            const bool comparable = std::fabs(w.ks_mean - best_walk.ks_mean) <= kKsNoise;
            if (closer ||
                (comparable &&
                 (w.synthesized_share <= target || w.synthesized_share < best_walk.synthesized_share - 0.005)))
                best = p, best_walk = w;
        }
        leave = best;
        g.transitions = initial;
        balance_weights(n, g.transitions, g.playable, float(leave));
        g.walk = simulate_walk(n, g.transitions, g.playable, leave, kFrames, kRuns, &values);
    }
    // Too few random decisions (few locations, one likely choice each), or simulated runs that
    // settle into a fixed period: flatten the weights, then leave more often.
    for (int round = 0; round < 5 && (g.walk.surprise < 12 || g.walk.periodic_runs > 0); ++round) {
        if (round < 2) {
            for (Transition& t : g.transitions) t.weight = std::pow(t.weight, 0.35f);
        } else {
            // Past 1/2 the leave decision itself is less random, and the frames just after
            // each location are skipped more often (coverage).
            leave = std::max(leave, std::min(0.5, leave + 0.15));
        }
        g.walk = simulate_walk(n, g.transitions, g.playable, leave, kFrames, kRuns, &values);
    }
    // Attractors: a stretch of n/4 frames holding far more than its share of the walk loses
    // weight on the choices that land in it (where a location has others), a few rounds.
    const uint32_t window = std::max<uint32_t>(1, n / 4);
    for (int round = 0; round < 8 && (g.walk.worst_stretch > 1.6 || g.walk.rarest_visits < kMinVisits); ++round) {
        // Over-visited: choices landing in the hot stretch lose weight. Under-visited: choices
        // landing shortly before the rarest frame gain it.
        const bool hot = g.walk.worst_stretch > 1.6;
        const uint32_t lo =
            hot ? g.walk.worst_start : uint32_t(std::max(0.0f, float(g.walk.rarest) - spacing_of(n, params)));
        const uint32_t hi = hot ? lo + window : g.walk.rarest + 1;
        const float factor = hot ? 0.4f : 2.5f;
        bool changed = false;
        for (size_t i = 0; i < g.transitions.size();) {
            size_t j = i;
            while (j < g.transitions.size() && g.transitions[j].from == g.transitions[i].from) ++j;
            if (j - i >= 2)
                for (size_t k = i; k < j; ++k)
                    if (g.transitions[k].landing >= lo && g.transitions[k].landing < hi) {
                        g.transitions[k].weight *= factor;
                        changed = true;
                    }
            i = j;
        }
        if (!changed) break;
        g.walk = simulate_walk(n, g.transitions, g.playable, leave, kFrames, kRuns, &values);
    }
    // Source-likeness: a coordinate search on the weights against the walk's estimated KS
    // distances (the judge's figures), the choices least like the source's steps first (a long
    // spline accelerates less than any of them). A change is kept where the estimate drops by more than its noise and
    // coverage, spread and randomness hold; ways out of frames with one choice are not choices.
    std::vector<std::pair<double, size_t>> unlike;
    for (size_t i = 0; i < g.transitions.size(); ++i) {
        double score = 0;
        for (float a : values.accel[i]) {
            const auto& s = values.source_accel;
            const double q =
                double(std::lower_bound(s.begin(), s.end(), a) - s.begin()) / double(std::max<size_t>(1, s.size()));
            score += std::fabs(2 * q - 1);
        }
        unlike.push_back({score, i});
    }
    std::sort(unlike.begin(), unlike.end(), [](auto& a, auto& b) { return a.first > b.first; });
    auto choices_at = [&](uint32_t from) {
        size_t c = 0;
        for (const Transition& t : g.transitions) c += t.from == from;
        return c;
    };
    int budget = 64;   // simulations
    for (int round = 0; round < 2 && budget > 0; ++round)
        for (size_t u = 0; u < unlike.size() && budget > 0; ++u) {
            Transition& t = g.transitions[unlike[u].second];
            if (choices_at(t.from) < 2) continue;
            for (float factor : {0.35f, 2.5f}) {
                const float saved = t.weight;
                t.weight *= factor;
                --budget;
                const WalkFigures w = simulate_walk(n, g.transitions, g.playable, leave, kFrames, kRuns, &values);
                const WalkFigures& c = g.walk;
                const bool better = w.ks_mean < c.ks_mean - kKsNoise && w.ks_accel_mean <= c.ks_accel_mean &&
                    w.ks_speed_mean <= c.ks_speed_mean && w.coverage >= std::min(1.0, c.coverage) &&
                    w.rarest_visits >= std::min(kMinVisits, c.rarest_visits) &&
                    w.worst_stretch <= std::max(1.6, c.worst_stretch) && w.periodic_runs <= c.periodic_runs &&
                    w.surprise >= std::min(12.0, c.surprise);
                if (better) {
                    g.walk = w;
                    break;
                }
                t.weight = saved;
            }
        }
    g.leave_probability = float(leave);
}

}   // namespace detail

}   // namespace motex
