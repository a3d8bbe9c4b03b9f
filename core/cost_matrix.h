// The cost between every two frames of a sequence: the O(frames^2 x vertices) hot loop
// of a build. cost(i, j) is small when frame j could stand in for frame i: same
// positions, same directions of motion, same accelerations.
#pragma once
#include <cstdint>
#include <vector>

#include "core/mesh_sequence.h"
#include "core/progress.h"

namespace motex {

// Weights of the cost terms. Terms are normalized so the defaults fit any mesh size and speed:
// distances are divided by the source's RMS per-frame vertex displacement ("one step"),
// so position cost 1 means "about one frame of motion apart".
struct CostParams {
    float position_weight = 1.0f;      // mean_v |p_i - p_j|^2 / step^2
    float velocity_weight = 1.0f;      // max over moving vertices of |u_i - u_j|^2, u = unit velocity (0..4)
    float acceleration_weight = 1.0f;  // mean_v |a_i - a_j|^2 / step^2
    float reversal_weight = 4.0f;      // added when more than reversal_share of moving vertices move against the morph
    float reversal_share = 0.20f;      //   direction (p_j - p_i) at frame i
    float moving_threshold = 0.1f;     // a vertex is "moving" if its speed > this x the RMS step
};

// Per-frame kinematics derived from a sequence: positions, velocities, unit velocities and
// accelerations, with the normalization constants. Velocity is the central difference
// (one-sided at the ends); acceleration the second difference (copied from the neighbour at the ends).
struct Kinematics {
    uint32_t frame_count = 0;
    uint32_t vertex_count = 0;
    float step = 1.0f;          // RMS per-frame vertex displacement (>0)
    std::vector<float> velocity;       // same layout as MeshSequence::positions
    std::vector<float> acceleration;   // same layout
};
Kinematics kinematics(const MeshSequence& seq);

// Dense row-major n x n matrix; cost(i, j) = values[i * n + j]. cost(i, i) == 0.
struct CostMatrix {
    uint32_t n = 0;
    std::vector<float> values;
    float operator()(uint32_t i, uint32_t j) const { return values[size_t(i) * n + j]; }
};

// Optimized: multi-threaded (threads <= 0: all cores), blocked for cache, vectorized.
CostMatrix compute_cost_matrix(const MeshSequence& seq, const CostParams& params, int threads = 0,
                               const ProgressFn& progress = {});

// Straightforward single-threaded implementation of the same definition; the benchmark
// baseline and the tests' oracle. Results agree with compute_cost_matrix to ~1e-4 relative.
CostMatrix reference_cost_matrix(const MeshSequence& seq, const CostParams& params);

}  // namespace motex
