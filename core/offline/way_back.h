// Ranking a one-shot's ways back from its last frame by how the loop they close plays.
//
// A way back from the last frame to frame e closes the loop e .. last, morph, e: what the walk
// shows between two passes. The judge compares the output's per-step accelerations (max vertex
// second difference) with the source's; a long spline between distant poses accelerates less
// than any source step, so its frames add low-acceleration mass in proportion to their share.
// Landings differ a lot in that respect (a spline to a pose it approaches at speed turns
// harder than one to a pose at rest), so ways back are ranked by the Kolmogorov-Smirnov
// distance between the loop's accelerations and the source's, not by synthesized share alone;
// the same for the per-step mean vertex speed (the judge's second distribution).
#pragma once
#include <vector>

#include "core/format/frame_view.h"
#include "core/format/transition.h"
#include "core/offline/walk_check.h"

namespace motex {

// The source's per-step figures, each sorted: accelerations (interior frames) and mean vertex
// step lengths (every step).
struct SourceSteps {
    std::vector<float> accel, speed;
};
SourceSteps sorted_source_steps(const FrameView& src);

// The larger of the two KS distances between the loop landing .. from, t's frames, landing
// (every step of it, the joins included) and the source. t must be a backward transition.
double loop_ks(const FrameView& src, const Transition& t, const SourceSteps& source);

// What the frames of `ts` and of the source contribute to a simulated walk's KS estimate
// (core/offline/walk_check.h), aligned with `ts`.
StepValues step_values(const FrameView& src, const std::vector<Transition>& ts);

}   // namespace motex
