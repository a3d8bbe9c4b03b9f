// Synthesized transition frames: cubic Hermite splines and cross-blends, and the choice of
// their length by measurement: the fewest steps whose frames, joined to the source frames on
// both sides, keep acceleration and motion reversals within the source's own range
// (core/runtime/motion_stats.h defines both measures).
#pragma once
#include <cstdint>
#include <vector>

#include "core/format/frame_view.h"
#include "core/runtime/motion_stats.h"
#include "core/format/transition.h"

namespace motex {

enum class TransitionMode : uint8_t {
    Auto = 0,   // per transition, whichever of spline and blend measures better
    Spline = 1,
    Blend = 2,   // splines only where a blend has no window (e.g. leaving a one-shot's last frame)
};
const char* to_string(TransitionMode m);

struct MorphLimits {
    float max_accel = 0;        // largest vertex second difference allowed
    float max_flip_share = 0;   // largest share of moving vertices allowed to reverse in one step
    float moving_speed = 0;     // a vertex moves above this per step (1e-4 of the diagonal)
    // Tempo: a transition's mean vertex speed stays within [1 / speed_band, speed_band] x the
    // source's speed around its ends (0: not checked; textures built before it).
    float speed_band = 0;
    float speed_floor = 0;     // speeds below this (near-still source) count as equal
    float typical_speed = 0;   // the source's mean vertex speed: a long morph may always move this fast
    // Slower than 1 / slow_band x the source's speed around its ends is too slow (0: speed_band).
    // Only the build widens it, for a way into frames nothing else reaches; not stored.
    float slow_band = 0;
    uint16_t max_steps = 64;   // longest transition considered
};
MorphLimits morph_limits(const MotionStats& stats, float accel_budget, float flip_margin, int max_steps);

// Whether frames of `t` can be formed from `src` (ranges; blends need both windows).
bool feasible(const FrameView& src, const Transition& t);
// Frames 1 .. t.steps-1, frame-major xyz, written to out (size (steps-1) * vertices * 3):
// frame k is apply(src, terms_of(src.frame_count, t, k)) (core/runtime/frame_terms.h).
void synthesize(const FrameView& src, const Transition& t, float* out);
std::vector<float> synthesize(const FrameView& src, const Transition& t);

struct MorphPlan {
    Transition transition;
    float max_accel = 0;   // over the joined chain from-1 .. landing+1
    float flip_share = 0;
    float speed_ratio = 1;   // mean vertex speed of its steps over the source's around its ends
    bool within_limits = false;
};

// Measures `t` over the chain x[from-1], x[from], synthesized..., x[landing], x[landing+1].
MorphPlan measure(const FrameView& src, const Transition& t, const MorphLimits& limits);

// Leaves `from` and lands exactly on `landing` (on-demand transitions).
MorphPlan plan_to(const FrameView& src, uint32_t from, uint32_t landing, TransitionMode mode,
                  const MorphLimits& limits);
// Leaves `from`, matched with frame `match` (cost(from, match) is low): lands on match + steps,
// so the animation keeps its timing through the transition (graph transitions). The landing is
// never the last frame, so playback always continues normally after it.
MorphPlan plan_matched(const FrameView& src, uint32_t from, uint32_t match, TransitionMode mode,
                       const MorphLimits& limits);

// Leaves `from` by retracing the source backwards to `landing` < from (TransitionKind::Retrace),
// with the shortest turns that keep its frames within `limits` (else the least over them; a
// plan without a retrace when none fits limits.max_steps).
MorphPlan plan_retrace(const FrameView& src, uint32_t from, uint32_t landing, const MorphLimits& limits);

}   // namespace motex
