// Cost-matrix heatmap: one pixel (or `scale` pixels) per frame pair, log-scaled colour,
// chosen transitions marked. Same code for `motex plot` and the daemon's heatmap endpoint.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "core/transition.h"

namespace motex {

struct PlotOptions {
    int scale = 0;               // pixels per frame; 0 = fit about 512 px
};

// PNG bytes. Row i, column j = cost(i, j); a transition from -> landing is marked at (from, landing).
std::vector<uint8_t> plot_cost_matrix_png(std::span<const float> cost, uint32_t n,
                                          std::span<const Transition> transitions,
                                          const PlotOptions& options = {});

}  // namespace motex
