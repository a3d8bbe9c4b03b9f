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
    // Plays the source path itself, at fractional source time tau (frames floor(tau) and
    // floor(tau) + 1 interpolated; linear extrapolation past either end of the clip): tau keeps
    // from's forward tempo, slows evenly to rest and turns over turn_steps() steps (back at
    // `from` at tempo -1), plays the source backwards frame by frame to `landing`, and turns
    // again over turn_steps() steps, arriving at `landing` at tempo +1. For long ways back of
    // one-shots: its frames accelerate and move like the source's, where a long spline between
    // distant poses barely accelerates. Needs landing < from and steps - (from - landing) even
    // and >= 2; an odd turn_steps() turns at a half step, so the motion rests on one repeated
    // frame instead of reversing every moving vertex at once.
    Retrace = 4,
};
inline constexpr TransitionKind kLastTransitionKind = TransitionKind::Retrace;   // readers reject kinds past it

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
    // Steps each turn of a Retrace transition takes: (steps - (from - landing)) / 2 (0 when the
    // record is not a well-formed retrace).
    uint32_t turn_steps() const {
        if (landing >= from || steps <= from - landing || (steps - (from - landing)) % 2 != 0) return 0;
        return (steps - (from - landing)) / 2u;
    }
    // The source frame a Retrace's synthesized `step` shows as it is (weight 1), between its
    // turns: from - (step - turn_steps()); -1 at the turns (and for any other kind).
    int64_t retraced_frame(uint32_t step) const {
        const uint32_t turn = kind == TransitionKind::Retrace ? turn_steps() : 0;
        if (turn == 0 || step <= turn || step >= turn + (from - landing)) return -1;
        return int64_t(from) - int64_t(step - turn);
    }
    // Same frames played (cost and weight aside).
    bool same_path(const Transition& o) const {
        return from == o.from && landing == o.landing && steps == o.steps && kind == o.kind;
    }
};
static_assert(sizeof(Transition) == 20, "Transition is a file record");

}   // namespace motex
