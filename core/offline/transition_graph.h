// Choosing a motion texture's transitions from its cost matrix, and the playable set.
//
//  1. Candidates: for every frame `from`, the local minima of cost(from, match) over `match`
//     (at least `min_jump` frames away), cheapest first across the whole matrix.
//  2. Spacing: a candidate opens a new location only if no location lies within `spacing` frames;
//     a location takes up to `max_choices` transitions with distinct landings.
//  3. Each accepted candidate is planned (core/runtime/morph.h): cut, or the shortest spline/blend whose
//     frames stay within the source's acceleration and reversal range. Candidates that cannot be
//     made smooth are dropped.
//  4. No dead ends: the last frame always gets a way out (a direct wrap to frame 0 for loops, else
//     the ways back whose loop plays most like the source, core/offline/way_back.h; retraces of
//     the source where no other way back's loop is within the judge's KS target), frame 0 gets
//     a way in, and playback is restricted to the largest strongly connected set of frames (frame -> frame + 1 and frame -> landing edges).
//  5. Weights: choices are weighted so the random walk covers the clip evenly (balance_weights).
//  6. The walk itself is simulated (core/offline/walk_check.h): the leave probability is the largest that
//     keeps synthesized frames a small share of the output (Video Textures: "keep playing" is the
//     likely choice; the walk's estimated KS distances to the source come first), and stretches
//     the walk over-visits lose the transitions that feed them.
#pragma once
#include <cstdint>
#include <vector>

#include "core/offline/build.h"
#include "core/offline/cost_matrix.h"
#include "core/format/frame_view.h"
#include "core/runtime/morph.h"
#include "core/offline/walk_check.h"

namespace motex {

struct TransitionGraph {
    std::vector<Transition> transitions;
    std::vector<uint8_t> playable;
    // Statistics for the metadata.
    uint32_t locations = 0;
    uint32_t candidates_planned = 0;
    uint32_t rejected = 0;             // planned but not smooth enough
    uint32_t forced_over_limits = 0;   // kept although over the limits (only to avoid a dead end)
    bool loop = false;                 // the clip's last -> first step is one of its own steps
    float leave_probability = 0.5f;    // chosen so synthesized frames stay a minority (see walk)
    WalkFigures walk;                  // the simulated walk with the final graph
};

TransitionGraph select_transitions(const FrameView& src, const CostMatrix& cost, const TransitionParams& params,
                                   const MorphLimits& limits, const ProgressFn& progress = {});

// Sets the weights of the choices at each location so that playback visits source frames as evenly
// as the graph allows: choices landing on frames the random walk rarely reaches gain weight (the
// walk's stationary distribution is solved, a few multiplicative rounds). Sorts `transitions`.
void balance_weights(uint32_t frame_count, std::vector<Transition>& transitions, const std::vector<uint8_t>& playable,
                     float leave_probability);

// Marks the largest strongly connected set of frames, as playback moves through them (a
// transition is taken only after a normal step into its `from`); drops transitions leaving
// it. `leavable` (optional): the frames of that set playback reaches by a normal step, where
// a new transition would be taken.
void restrict_to_strongly_connected(uint32_t frame_count, std::vector<Transition>& transitions,
                                    std::vector<uint8_t>& playable, std::vector<uint8_t>* leavable = nullptr);

}   // namespace motex
