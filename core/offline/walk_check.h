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
    double coverage = 1;        // least share, over runs, of playable frames shown (visited, or replayed by a retrace)
    double worst_stretch = 0;   // most over runs and stretches of n/4 frames: visits share / fair share
    uint32_t worst_start = 0;   // first frame of that stretch
    double synthesized_share = 0;   // mean over runs
    uint32_t rarest = 0;            // the playable frame visited least (summed over runs)
    double rarest_visits = 0;       // its mean visits per run: a frame seen ~3 times a run is missed by some
    // Randomness: sum of -ln(probability of the likeliest outcome) over the walk's decisions, per
    // 1,000 frames (least over runs). Near 0 the output repeats with a fixed period.
    double surprise = 0;
    // Runs whose second half repeats with a fixed period (the judge's test, core/tools/analysis.cpp),
    // source frames and each transition's morph frames as distinct tokens.
    int periodic_runs = 0;
    // With StepValues: the judge's two KS distances (per-step max vertex acceleration, per-step
    // mean vertex speed, output against source), estimated from each run's frames; the larger
    // of the two, mean and max over runs (0 without StepValues).
    double ks_mean = 0, ks_max = 0;
    double ks_accel_mean = 0, ks_speed_mean = 0;   // each distance alone, mean over runs
};

// What each frame of a walk contributes to the judge's per-step distributions: a source frame f
// played on contributes frame_accel[f] and frame_speed[f] (its step to f + 1); a transition's
// synthesized frame k (1 .. steps - 1) contributes accel[i][k - 1] and speed[i][k], where i is
// the transition's index and speed[i][0] replaces the step out of its `from` (core/offline/way_back.h
// fills it). Joins are approximated by the values either side.
struct StepValues {
    std::vector<float> source_accel, source_speed;   // the source's, sorted
    std::vector<float> frame_accel, frame_speed;     // per source frame
    std::vector<std::vector<float>> accel, speed;    // per transition
};

// `runs` walks of `frames` frames from different start frames and random streams. `values`
// (optional, aligned with `transitions`): also estimate the KS distances.
WalkFigures simulate_walk(uint32_t frame_count, const std::vector<Transition>& transitions,
                          const std::vector<uint8_t>& playable, double leave_probability, uint64_t frames, int runs,
                          const StepValues* values = nullptr);

// Two-sample Kolmogorov-Smirnov statistic of two sorted samples (1 when either is empty).
double ks_sorted(const std::vector<float>& a, const std::vector<float>& b);

}   // namespace motex
