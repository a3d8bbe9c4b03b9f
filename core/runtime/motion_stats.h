// Per-step motion measurements shared by morph planning (build and on-demand) and quality
// analysis, so that what the planner bounds is exactly what `motex analyze` reports.
//
// For three consecutive frames a, b, c of any sequence (source or output):
//   accel   = max over vertices of |c - 2b + a|
//   flips   = share of moving vertices whose velocity reverses, cos(b - a, c - b) < -0.5;
//             a vertex is moving when both |b - a| and |c - b| exceed the moving speed.
//             flip_share: steps where fewer than kMinMovingShare of the vertices move report 0;
//             reversal_share (what planning and analysis use): no such floor.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/format/frame_view.h"

namespace motex {

inline constexpr float kMovingSpeedFactor = 0.1f;   // moving speed = this x RMS step
inline constexpr float kMinMovingShare = 0.01f;

float max_second_difference(const float* a, const float* b, const float* c, uint32_t vertex_count);
float flip_share(const float* a, const float* b, const float* c, uint32_t vertex_count, float moving_speed);
// Reversal share with no floor on the number of moving vertices: the judge's definition
// (every vertex moving more than `moving_speed` in both steps counts, however few they are).
float reversal_share(const float* a, const float* b, const float* c, uint32_t vertex_count, float moving_speed);
// All three figures of the frames a, b, c in one pass (what morph planning measures per step):
// max_second_difference, reversal_share and mean_step_length(b, c).
struct StepFigures {
    float accel = 0, reversal = 0, step_out = 0;
};
StepFigures step_figures(const float* a, const float* b, const float* c, uint32_t vertex_count, float moving_speed);
// Mean over vertices of |b - a|: one step's "speed".
float mean_step_length(const float* a, const float* b, uint32_t vertex_count);
// RMS over vertices of |b - a|.
float rms_distance(const float* a, const float* b, uint32_t vertex_count);

// Thresholds relative to the bounding-box diagonal d, the same for every clip.
inline constexpr float kReversalMovingOfDiagonal = 1e-4f;   // a vertex "moves" above this per step
inline constexpr float kCoverageOfDiagonal = 1e-3f;         // an output frame "shows" a source frame

// Whether the clip plays as a loop: its last -> first step looks like one of its own steps
// (length and acceleration within the clip's range). A one-shot's last -> first is no step.
bool plays_as_loop(const FrameView& src);

struct MotionStats {
    float rms_step = 0;         // RMS per-frame vertex displacement
    float moving_speed = 0;     // kReversalMovingOfDiagonal x diagonal: reversals count every moving vertex
    float max_accel = 0;        // largest accel over interior frames
    float max_flip_share = 0;   // largest flips over interior frames
    float diagonal = 0;         // bounding-box diagonal over all frames
    float mean_speed = 0;       // mean over steps of the mean vertex step length
};
MotionStats source_stats(const FrameView& src);

// Two-sample Kolmogorov-Smirnov statistic of two ascending, non-empty samples: the largest gap
// between their empirical CDFs. The build's walk estimate (float) and `motex analyze` (double)
// both measure the judge's KS with it.
template <class A, class B>
double ks_of_sorted(const A& a, const B& b) {
    size_t i = 0, j = 0;
    double d = 0;
    while (i < a.size() && j < b.size()) {
        const auto x = std::min(a[i], b[j]);
        while (i < a.size() && a[i] <= x) ++i;
        while (j < b.size() && b[j] <= x) ++j;
        d = std::max(d, std::fabs(double(i) / double(a.size()) - double(j) / double(b.size())));
    }
    return d;
}

}   // namespace motex
