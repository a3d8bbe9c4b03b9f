// A played frame as a weighted sum of at most four source frames (issue 12):
//   positions[i] = sum over terms of weight * source_frame(frame)[i]
// A source frame is one term (weight 1); a blend step two; a spline step up to four (its end
// tangents are differences of neighbouring source frames). The weights of every frame sum to 1,
// so a client may also write a frame as base + sum weight * (source - base) for any base frame
// (the GLB writer does: morph targets are displacements from one base frame).
//
// Terms are part of the determinism contract: the same texture version and seed give the same
// terms, bit for bit, and the player's positions are computed from exactly these float weights.
#pragma once
#include <cstdint>

#include "core/format/frame_terms.h"   // the FrameTerms type
#include "core/format/frame_view.h"
#include "core/format/transition.h"

namespace motex {

// The terms of step `step` of `t` on a clip of `frame_count` source frames: step 0 is `from`,
// step `steps` is `landing` (a cut's only step), 1 .. steps-1 are its synthesized frames:
//   blend k of T:  (from + k, 1 - w), (landing - T + k, w) with w = smoothstep(k / T);
//   spline k of T: h00 p[from] + h10 v0 + h01 p[landing] + h11 v1 (cubic Hermite), the end
//     tangents v0 = p[from] - p[from-1] (from == 0: p[1] - p[0]) and v1 = p[landing+1] -
//     p[landing] (landing == last: p[landing] - p[landing-1]) expanded into frame weights;
//   braked k of T, B = T / 3: k <= B: p[from] + (k - k^2 / 2B) v0; then the spline from rest at
//     p[from] + B/2 v0 (zero tangent) to p[landing], v1 over the T - B steps left;
//   retrace k of T, D = turn_steps(), M = from - landing: the source path at time tau (frames
//     floor(tau), floor(tau) + 1 interpolated, the end segments extended past the clip),
//     tau = from + k - k^2 / D for k <= D, from - (k - D) up to k = D + M (source frames, backwards),
//     then landing - j + j^2 / D with j = T - k.
// Equal frames merged, zero weights dropped, sorted by frame. O(1). The transition must be one
// that feasible() accepts on such a clip (frame_count >= 2); throws std::out_of_range when
// `step` > t.steps.
FrameTerms terms_of(uint32_t frame_count, const Transition& t, uint16_t step);

// out[i] = sum of weight * src.frame(frame)[i] over the terms in order, each product and the
// sum in double (a float times a float is exact in double, so fused or not, every build gives
// the same bits), rounded once to float. The one weighted sum: synthesize() uses it.
void apply(const FrameView& src, const FrameTerms& terms, float* out);

}   // namespace motex
