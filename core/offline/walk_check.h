// What the random walk of playback actually does with a transition graph, checked at build time
// by simulating it (Player's rules: leave with `leave_probability` at a location after a normal
// step, always at a dead end; choices by weight; a transition shows steps - 1 synthesized frames,
// then its landing). The build uses it to pick the leave probability (synthesized share) and to
// find attractors: stretches of the clip the walk over-visits.
#pragma once
#include <cstdint>
#include <vector>

#include "core/format/transition.h"

namespace motex {

struct WalkFigures {
    double coverage = 1;            // least share, over runs, of playable frames visited
    double worst_stretch = 0;       // most over runs and stretches of n/4 frames: visits share / fair share
    uint32_t worst_start = 0;       // first frame of that stretch
    double synthesized_share = 0;   // mean over runs
    uint32_t rarest = 0;            // the playable frame visited least (summed over runs)
    double rarest_visits = 0;       // its mean visits per run: a frame seen ~3 times a run is missed by some
    // Randomness: sum of -ln(probability of the likeliest outcome) over the walk's decisions, per
    // 1,000 frames (least over runs). Near 0 the output repeats with a fixed period.
    double surprise = 0;
    // Runs whose second half repeats with a fixed period (the judge's test, core/tools/analysis.cpp),
    // source frames and each transition's morph frames as distinct tokens.
    int periodic_runs = 0;
};

// `runs` walks of `frames` frames from different start frames and random streams.
WalkFigures simulate_walk(uint32_t frame_count, const std::vector<Transition>& transitions,
                          const std::vector<uint8_t>& playable, double leave_probability, uint64_t frames, int runs);

}   // namespace motex
