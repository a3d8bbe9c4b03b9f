// Weights and leave probability of a transition graph, tuned on simulated random walks
// (core/offline/walk_check.h). Internal to select_transitions (core/offline/transition_graph.cpp).
#pragma once
#include <cstdint>

#include "core/offline/transition_graph.h"

namespace motex::detail {

// Every playable frame should be seen about this often in a 2,000-frame walk (fewer: some
// seeds miss it; the judge counts coverage per run).
inline constexpr double kMinVisits = 5;

// Balances the weights of g.transitions, picks g.leave_probability and fills g.walk.
void tune_walk(uint32_t frame_count, TransitionGraph& g, const TransitionParams& params);

}   // namespace motex::detail
