// Per-step motion measurements shared by morph planning (build and on-demand) and quality
// analysis, so that what the planner bounds is exactly what `motex analyze` reports.
//
// For three consecutive frames a, b, c of any sequence (source or output):
//   accel   = max over vertices of |c - 2b + a|
//   flips   = share of moving vertices whose velocity reverses, cos(b - a, c - b) < -0.5;
//             a vertex is moving when both |b - a| and |c - b| exceed the moving speed.
//             Steps where fewer than kMinMovingShare of the vertices move report 0.
#pragma once
#include <cstdint>

#include "core/frame_view.h"

namespace motex {

inline constexpr float kMovingSpeedFactor = 0.1f;   // moving speed = this x RMS step
inline constexpr float kMinMovingShare = 0.01f;

float max_second_difference(const float* a, const float* b, const float* c, uint32_t vertex_count);
float flip_share(const float* a, const float* b, const float* c, uint32_t vertex_count, float moving_speed);

struct MotionStats {
    float rms_step = 0;        // RMS per-frame vertex displacement
    float moving_speed = 0;    // kMovingSpeedFactor x rms_step
    float max_accel = 0;       // largest accel over interior frames
    float max_flip_share = 0;  // largest flips over interior frames
    float diagonal = 0;        // bounding-box diagonal over all frames
};
MotionStats source_stats(const FrameView& src);

}  // namespace motex
