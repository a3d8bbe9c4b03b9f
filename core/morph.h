// Synthesized transition frames: cubic Hermite splines and cross-blends, and the choice of
// their length by measurement (the smallest number of steps whose frames keep acceleration and
// motion reversals within the source's own range).
#pragma once
#include <cstdint>
#include <vector>

#include "core/frame_view.h"
#include "core/transition.h"

namespace motex {

// Limits a synthesized transition must respect, measured on the frames it produces including
// the joins with the source frames on both sides. Derived from the source (see motion_stats.h).
struct MorphLimits {
    float max_accel = 0;        // largest vertex second difference allowed
    float max_flip_share = 0;   // largest share of moving vertices allowed to reverse in one step
    float moving_speed = 0;     // speed above which a vertex counts as moving
    uint16_t max_steps = 64;    // longest transition considered
};

// Frames `1 .. t.steps-1` of a transition, frame-major xyz (t.steps - 1 frames).
std::vector<float> synthesize(const FrameView& src, const Transition& t);

// Picks steps (and, for TransitionKind::Cut requests, whether a cut suffices) for leaving `from`
// and landing on `landing`, trying `kinds` in order of preference. Returns false if no length
// up to limits.max_steps meets the limits; `out` then holds the best found.
struct MorphPlan {
    Transition transition;
    float max_accel = 0;
    float flip_share = 0;
    bool within_limits = false;
};
MorphPlan plan_transition(const FrameView& src, uint32_t from, uint32_t landing, TransitionKind kind,
                          const MorphLimits& limits);

}  // namespace motex
