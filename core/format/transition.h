// A transition of a motion texture: a way to leave source frame `from` and continue the
// animation at source frame `landing`, `steps` frames later, with `steps - 1` synthesized
// frames in between. A cut (steps == 1) plays `from` then `landing` directly.
// Normal playback is the implicit cut from f to f + 1.
#pragma once
#include <cstdint>

namespace motex {

enum class TransitionKind : uint8_t {
    Cut = 0,      // no synthesized frames (steps == 1)
    Spline = 1,   // cubic Hermite spline from (x_from, v_from) to (x_landing, v_landing)
    Blend = 2,    // both sequences keep playing while they cross-fade: frames from+k and landing-steps+k
    // Comes to rest first, then a spline from rest: over the first braking_steps() steps x_from
    // keeps its velocity v_from, slowing evenly to 0 (it stops at x_from + braking/2 v_from); then
    // a Hermite spline from there, with zero tangent, to (x_landing, v_landing). For ends still
    // moving away from the landing (a cloth still settling): a spline would turn them round at
    // speed, a reversal of every moving vertex at once.
    Braked = 3,
};
inline constexpr TransitionKind kLastTransitionKind = TransitionKind::Braked;   // readers reject kinds past it

const char* to_string(TransitionKind k);

struct Transition {
    uint32_t from = 0;      // source frame after which we leave
    uint32_t landing = 0;   // source frame where normal playback resumes
    uint16_t steps = 1;     // frames from `from` to `landing`; steps - 1 are synthesized
    TransitionKind kind = TransitionKind::Cut;
    uint8_t reserved = 0;
    float cost = 0;     // cost-matrix value that selected it (lower is smoother)
    float weight = 1;   // relative probability among the choices at `from`
    uint32_t synthesized() const { return steps - 1u; }
    // Steps a Braked transition takes to come to rest: a third of them (at least 1).
    uint32_t braking_steps() const { return steps >= 3 ? steps / 3u : 1u; }
    // Same frames played (cost and weight aside).
    bool same_path(const Transition& o) const {
        return from == o.from && landing == o.landing && steps == o.steps && kind == o.kind;
    }
};
static_assert(sizeof(Transition) == 20, "Transition is a file record");

}   // namespace motex
