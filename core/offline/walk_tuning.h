// Weights and leave probability of a transition graph, tuned on simulated random walks
// (core/offline/walk_check.h). Internal to select_transitions (core/offline/transition_graph.cpp).
#pragma once
#include <cstdint>

#include "core/offline/transition_graph.h"

namespace motex::detail {

// Every playable frame should be seen about this often in a 2,000-frame walk (fewer: some
// seeds miss it; the judge counts coverage per run).
inline constexpr double kMinVisits = 5;

// Balances the weights of g.transitions, picks g.leave_probability and fills g.walk. Sorts
// g.transitions (sort_transitions).
void tune_walk(const FrameView& src, TransitionGraph& g, const TransitionParams& params);

// By from, landing, steps, kind: the order balance_weights and tune_walk leave.
void sort_transitions(std::vector<Transition>& ts);

}   // namespace motex::detail
