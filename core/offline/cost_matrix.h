// The cost between every two frames of a sequence: the O(frames^2 x vertices) hot loop
// of a build. cost(i, j) is small when frame j could stand in for frame i: same
// positions, same directions of motion, same accelerations.
//
// ---------------------------------------------------------------------------------------
// THE COST DEFINITION (both compute_cost_matrix and reference_cost_matrix implement it)
//
// Kinematics, per frame f of an n-frame clip, per vertex (x_f = position at frame f):
//   velocity      v_f = (x_{f+1} - x_{f-1}) / 2; one-sided at the ends: v_0 = x_1 - x_0,
//                 v_{n-1} = x_{n-1} - x_{n-2}.
//   acceleration  a_f = x_{f+1} - 2 x_f + x_{f-1}; a_0 = a_1, a_{n-1} = a_{n-2}; all 0 if n == 2.
//   step          = sqrt(mean over f in [0, n-2] and all vertices of |x_{f+1} - x_f|^2);
//                 if that is 0: 1e-6 x the bounding-box diagonal; if that is 0 too: 1.
//   moving        a vertex is moving at frame f if |v_f| > moving_threshold * step.
//   unit velocity u_f = v_f / |v_f| if moving, else 0.
//
// cost(i, i) = 0. For i != j, with s2 = step^2 and means/maxima over all vertices:
//   P    = mean_v |x_i - x_j|^2 / s2
//   U    = max_v  |u_i - u_j|^2                      (0..4)
//   A    = mean_v |a_i - a_j|^2 / s2
//   R_ij = (number of vertices moving at i with |x_j - x_i| > moving_threshold * step and
//           dot(v_i, x_j - x_i) < 0) / (number of vertices moving at i);  0 if none moves at i.
//          (A vertex that barely moves between the two frames is not "against" anything.)
//   cost(i, j) = position_weight * P + velocity_weight * U + acceleration_weight * A
//              + (R_ij > reversal_share ? reversal_weight * R_ij : 0)
// P, U and A are symmetric; R is not (R_ij and R_ji come from the same pass over a pair).
// ---------------------------------------------------------------------------------------
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/offline/isa.h"
#include "core/offline/mesh_sequence.h"
#include "core/offline/progress.h"

namespace motex {

// Weights of the cost terms. Terms are normalized so the defaults fit any mesh size and speed:
// distances are divided by the source's RMS per-frame vertex displacement ("one step"),
// so position cost 1 means "about one frame of motion apart".
struct CostParams {
    float position_weight = 1.0f;       // mean_v |p_i - p_j|^2 / step^2
    float velocity_weight = 1.0f;       // max_v |u_i - u_j|^2, u = unit velocity, 0 if not moving (0..4)
    float acceleration_weight = 1.0f;   // mean_v |a_i - a_j|^2 / step^2
    float reversal_weight = 4.0f;       // added when more than reversal_share of moving vertices move against the morph
    float reversal_share = 0.20f;       //   direction (p_j - p_i) at frame i
    float moving_threshold = 0.1f;      // a vertex is "moving" if its speed > this x the RMS step
};

// Per-frame kinematics derived from a sequence: positions, velocities, unit velocities and
// accelerations, with the normalization constants. Velocity is the central difference
// (one-sided at the ends); acceleration the second difference (copied from the neighbour at the ends).
struct Kinematics {
    uint32_t frame_count = 0;
    uint32_t vertex_count = 0;
    float step = 1.0f;                 // RMS per-frame vertex displacement (>0)
    std::vector<float> velocity;       // same layout as MeshSequence::positions
    std::vector<float> acceleration;   // same layout
};
Kinematics kinematics(const MeshSequence& seq);

// Just Kinematics::step (with its fallbacks), without building the velocity arrays.
float kinematic_step(const MeshSequence& seq);

// Dense row-major n x n matrix; cost(i, j) = values[i * n + j]. cost(i, i) == 0.
struct CostMatrix {
    uint32_t n = 0;
    std::vector<float> values;
    float operator()(uint32_t i, uint32_t j) const { return values[size_t(i) * n + j]; }
};

// Optimized: multi-threaded (threads <= 0: all cores), blocked for cache, vectorized.
// Progress: stage "cost matrix", done/total in frame pairs (i < j); called from the workers
// as tiles complete (serialized). Returning false throws motex::Cancelled.
CostMatrix compute_cost_matrix(const MeshSequence& seq, const CostParams& params, int threads = 0,
                               const ProgressFn& progress = {});

// Straightforward single-threaded implementation of the same definition; the benchmark
// baseline and the tests' oracle. Results agree with compute_cost_matrix to ~1e-4 relative.
CostMatrix reference_cost_matrix(const MeshSequence& seq, const CostParams& params);

// The terms of cost(i, j) as the reference computes them (double precision), for tests and
// diagnostics. `k` must be kinematics(seq).
struct CostTerms {
    double position = 0;             // P
    double velocity = 0;             // U
    double acceleration = 0;         // A
    double reversal = 0;             // R_ij
    uint32_t moving = 0;             // vertices moving at i (the denominator of R_ij)
    uint32_t against = 0;            // vertices counted against the morph (the numerator of R_ij)
    bool reversal_applied = false;   // R_ij > reversal_share
    double total = 0;                // cost(i, j)
};
CostTerms reference_cost_terms(const MeshSequence& seq, const Kinematics& k, const CostParams& params, uint32_t i,
                               uint32_t j);

namespace detail {
// Velocity and acceleration of frame f for vertices [v0, v1) (3 * (v1 - v0) floats each, xyz
// interleaved), exactly as in Kinematics. Shared by both implementations so they agree bit for bit.
void frame_kinematics(const MeshSequence& seq, uint32_t f, uint32_t v0, uint32_t v1, float* velocity,
                      float* acceleration);
// compute_cost_matrix with the size of its phase buffers (bytes; 1 chunk of 256 vertices per phase
// at least; the public function uses 8 MB) and the kernel's instruction set (the public function:
// best_isa(); one this CPU lacks throws std::invalid_argument). For tests of each path.
CostMatrix compute_cost_matrix(const MeshSequence& seq, const CostParams& params, int threads,
                               const ProgressFn& progress, size_t phase_bytes, Isa isa);
// sum over vertices of |x_{f+1} - x_f|^2 (double); kinematic_step adds these in frame order.
double step_sum(const MeshSequence& seq, uint32_t f);
// step from the sums of step_sum over all f in [0, n-2], with the fallbacks.
float step_from_sum(const MeshSequence& seq, double sum);
// u = v / |v| and true if |v| > threshold, else u = 0 and false.
bool unit_velocity(const float v[3], float threshold, float u[3]);
}   // namespace detail

}   // namespace motex
