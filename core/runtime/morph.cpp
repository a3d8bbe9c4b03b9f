#include "core/runtime/morph.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/runtime/frame_terms.h"

namespace motex {

const char* to_string(TransitionMode m) {
    switch (m) {
        case TransitionMode::Auto: return "auto";
        case TransitionMode::Spline: return "spline";
        case TransitionMode::Blend: return "blend";
    }
    return "?";
}

MorphLimits morph_limits(const MotionStats& stats, float accel_budget, float flip_margin, int max_steps) {
    MorphLimits l;
    l.max_accel = accel_budget * stats.max_accel;
    l.max_flip_share = stats.max_flip_share + flip_margin;
    l.moving_speed = stats.moving_speed;
    l.speed_band = 1.25f;
    l.speed_floor = kReversalMovingOfDiagonal * stats.diagonal;
    l.typical_speed = stats.mean_speed;
    l.max_steps = uint16_t(std::clamp(max_steps, 1, 1000));
    return l;
}

bool feasible(const FrameView& src, const Transition& t) {
    const uint32_t n = src.frame_count;
    if (t.from >= n || t.landing >= n || t.steps == 0) return false;
    switch (t.kind) {
        case TransitionKind::Cut: return t.steps == 1;
        case TransitionKind::Spline: return t.steps >= 2;
        case TransitionKind::Braked: return t.steps >= 3 && n >= 2;
        case TransitionKind::Retrace: return t.turn_steps() >= 1 && n >= 2;
        case TransitionKind::Blend:
            // frames from+1 .. from+steps-1 and landing-steps+1 .. landing-1 must exist
            return t.steps >= 2 && t.from + t.steps - 1 < n && t.landing + 1 >= t.steps;
    }
    return false;
}

// Every synthesized frame is its terms' weighted sum (core/runtime/frame_terms.h), so what the player
// returns and what a client rebuilds from the terms are the same sum of the same float weights.
void synthesize(const FrameView& src, const Transition& t, float* out) {
    const size_t m = src.floats_per_frame();
    for (uint32_t k = 1; k < t.steps; ++k) apply(src, terms_of(src.frame_count, t, uint16_t(k)), out + (k - 1) * m);
}

std::vector<float> synthesize(const FrameView& src, const Transition& t) {
    std::vector<float> out(size_t(t.steps > 0 ? t.steps - 1 : 0) * src.floats_per_frame());
    synthesize(src, t, out.data());
    return out;
}

MorphPlan measure(const FrameView& src, const Transition& t, const MorphLimits& limits) {
    MorphPlan plan;
    plan.transition = t;
    std::vector<float> mid = synthesize(src, t);
    const size_t m = src.floats_per_frame();
    // The chain the viewer sees around the transition.
    std::vector<const float*> chain;
    if (t.from > 0) chain.push_back(src.frame(t.from - 1));
    chain.push_back(src.frame(t.from));
    for (uint32_t k = 1; k < t.steps; ++k) chain.push_back(mid.data() + (k - 1) * m);
    chain.push_back(src.frame(t.landing));
    if (t.landing + 1 < src.frame_count) chain.push_back(src.frame(t.landing + 1));
    plan.within_limits = true;
    std::vector<float> step_out(chain.size(), 0.0f);   // step_out[i]: mean length of chain[i] -> chain[i + 1]
    for (size_t i = 1; i + 1 < chain.size(); ++i) {
        const StepFigures f = step_figures(chain[i - 1], chain[i], chain[i + 1], src.vertex_count, limits.moving_speed);
        step_out[i] = f.step_out;
        plan.max_accel = std::max(plan.max_accel, f.accel);
        plan.flip_share = std::max(plan.flip_share, f.reversal);
        if (f.accel > limits.max_accel || f.reversal > limits.max_flip_share) plan.within_limits = false;
    }
    if (limits.speed_band > 0) {
        // Tempo: the transition's steps move at the source's speed around its two ends (no
        // slow-motion ease over a long morph, no rush), each step compared to the speed
        // interpolated between the step into `from` and the step out of `landing`.
        const size_t first = t.from > 0 ? 1 : 0;   // chain[first] is x[from]
        const uint32_t nv = src.vertex_count;
        const float v0 = t.from > 0 ? mean_step_length(src.frame(t.from - 1), src.frame(t.from), nv)
                                    : mean_step_length(src.frame(0), src.frame(1), nv);
        const float v1 = t.landing + 1 < src.frame_count
            ? mean_step_length(src.frame(t.landing), src.frame(t.landing + 1), nv)
            : mean_step_length(src.frame(t.landing - 1), src.frame(t.landing), nv);
        double moved = 0, expected = 0, allowed = 0;
        for (uint32_t k = 0; k < t.steps; ++k) {
            const float u = (float(k) + 0.5f) / float(t.steps), local = (1 - u) * v0 + u * v1;
            moved += first + k >= 1 ? step_out[first + k] : mean_step_length(chain[0], chain[1], nv);
            expected += local;
            allowed += std::max(local, limits.typical_speed);   // between still ends: the usual pace
        }
        const double floor = double(limits.speed_floor) * t.steps;
        const double slow = std::max(moved, floor) / std::max(expected, floor);
        const double fast = std::max(moved, floor) / std::max(allowed, floor);
        plan.speed_ratio = float(fast > 1 ? fast : slow < 1 ? slow : 1.0);
        const float slow_band = limits.slow_band > 0 ? limits.slow_band : limits.speed_band;
        if (fast > limits.speed_band || slow * slow_band < 1) plan.within_limits = false;
    }
    return plan;
}

namespace {

// How far a plan is over its limits (0 when within): to pick the least bad when none fits.
float excess(const MorphPlan& p, const MorphLimits& l) {
    float a = l.max_accel > 0 ? p.max_accel / l.max_accel : p.max_accel;
    float f = p.flip_share - l.max_flip_share;
    float s = l.speed_band > 0 ? std::fabs(std::log(p.speed_ratio)) - std::log(l.speed_band) : 0.0f;
    return std::max(0.0f, a - 1.0f) + std::max(0.0f, f) * 10.0f + std::max(0.0f, s);
}

// Tries cut, then for each length the kinds `mode` allows; the shortest length that fits wins,
// and between kinds at that length the one with the lower acceleration.
template <class LandingFor>
MorphPlan search(const FrameView& src, uint32_t from, TransitionMode mode, const MorphLimits& limits,
                 LandingFor landing_for) {
    MorphPlan best;
    float best_excess = std::numeric_limits<float>::max();
    bool have = false;
    bool all_slow = true;   // every kind measured at this length was smooth but too slow
    MorphPlan last;         // the plan consider() measured last
    auto consider = [&](const Transition& t) -> bool {
        if (!feasible(src, t)) return false;
        MorphPlan p = measure(src, t, limits);
        last = p;
        all_slow &= p.speed_ratio < 1 && p.max_accel <= limits.max_accel && p.flip_share <= limits.max_flip_share;
        float e = excess(p, limits);
        if (!have || e < best_excess || (e == best_excess && p.max_accel < best.max_accel)) {
            best = p;
            best_excess = e;
            have = true;
        }
        return p.within_limits;
    };
    const uint32_t nv = src.vertex_count;
    auto speed_in = [&](uint32_t f) {
        return f > 0 ? mean_step_length(src.frame(f - 1), src.frame(f), nv)
                     : mean_step_length(src.frame(0), src.frame(1), nv);
    };
    auto speed_out = [&](uint32_t f) {
        return f + 1 < src.frame_count ? mean_step_length(src.frame(f), src.frame(f + 1), nv) : speed_in(f);
    };
    const float v0 = limits.speed_band > 0 ? speed_in(from) : 0.0f;
    // Every length up to 10, then about 10 % apart: long morphs need not be exact to the frame.
    for (uint32_t steps = 1; steps <= limits.max_steps; steps += steps < 10 ? 1 : std::max(1u, steps / 10)) {
        int64_t landing = landing_for(steps);
        if (landing < 0 || landing >= int64_t(src.frame_count)) continue;
        if (limits.speed_band > 0) {
            // Too few steps for the distance at the source's tempo: every path is too fast
            // (a path is at least as long as the chord), so skip measuring it.
            const double chord = mean_step_length(src.frame(from), src.frame(uint32_t(landing)), nv);
            const double floor = double(limits.speed_floor) * steps;
            const double v1 = speed_out(uint32_t(landing));
            double expected = 0;   // the most `measure` allows: max(local, typical) per step
            for (uint32_t k = 0; k < steps; ++k) {
                const double u = (k + 0.5) / steps;
                expected += std::max((1 - u) * v0 + u * v1, double(limits.typical_speed));
            }
            if (std::max(chord, floor) > 1.02 * limits.speed_band * std::max(expected, floor)) continue;
        }
        Transition t;
        t.from = from;
        t.landing = uint32_t(landing);
        t.steps = uint16_t(steps);
        bool fit = false;
        all_slow = true;
        if (steps == 1) {
            t.kind = TransitionKind::Cut;
            fit = consider(t);
        } else {
            Transition blend = t;
            blend.kind = TransitionKind::Blend;
            const bool blend_possible = mode != TransitionMode::Spline && feasible(src, blend);
            if (blend_possible) fit |= consider(blend);
            // Splines also stand in where a blend has no window (leaving the last frame).
            if (mode != TransitionMode::Blend || !blend_possible) {
                t.kind = TransitionKind::Spline;
                const bool spline_fit = consider(t);
                fit |= spline_fit;
                // Turned round at speed (ends still moving away from the landing): come to
                // rest first, at this length.
                if (!spline_fit && steps >= 3 && last.flip_share > limits.max_flip_share) {
                    t.kind = TransitionKind::Braked;
                    fit |= consider(t);
                }
            }
        }
        if (fit) break;   // `best` holds the better-measuring kind at this length
        // Smooth but already slower than the source: longer ones only get slower.
        if (all_slow && limits.speed_band > 0 && steps > 1) break;
    }
    if (!have) {
        best.transition.from = from;
        best.within_limits = false;
    }
    return best;
}

}   // namespace

MorphPlan plan_to(const FrameView& src, uint32_t from, uint32_t landing, TransitionMode mode,
                  const MorphLimits& limits) {
    return search(src, from, mode, limits, [&](uint32_t) { return int64_t(landing); });
}

MorphPlan plan_matched(const FrameView& src, uint32_t from, uint32_t match, TransitionMode mode,
                       const MorphLimits& limits) {
    // Landing needs a successor: the join after it is part of what was measured.
    return search(src, from, mode, limits, [&](uint32_t steps) {
        int64_t landing = int64_t(match) + steps;
        return landing + 1 < int64_t(src.frame_count) ? landing : -1;
    });
}

MorphPlan plan_retrace(const FrameView& src, uint32_t from, uint32_t landing, const MorphLimits& limits) {
    MorphPlan best;
    best.transition.from = from;
    if (landing >= from || from >= src.frame_count) return best;
    float best_excess = std::numeric_limits<float>::max();
    // The shortest turn that fits: a longer one only adds slow frames at the turn.
    for (uint32_t turn = 1; turn <= 32 && 2 * turn + (from - landing) <= limits.max_steps; ++turn) {
        Transition t;
        t.from = from;
        t.landing = landing;
        t.steps = uint16_t(2 * turn + (from - landing));
        t.kind = TransitionKind::Retrace;
        MorphPlan p = measure(src, t, limits);
        if (p.within_limits) return p;
        if (const float e = excess(p, limits); e < best_excess) best = p, best_excess = e;
    }
    return best;
}

}   // namespace motex
