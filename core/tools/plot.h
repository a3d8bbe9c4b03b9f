// Cost-matrix heatmap: one pixel (or `scale` pixels) per frame pair, log-scaled colour,
// chosen transitions marked. Same code for `motex plot` and the daemon's heatmap endpoint.
//
// Picture: row i (top to bottom), column j (left to right) = cost(i, j). Colour: viridis-like,
// log scale, dark blue/purple = cheap, yellow = expensive, clamped to the 1st..99th percentile of
// the finite off-diagonal values (the diagonal, 0, is darkest). A transition is marked where the
// matrix chose it, at (row from, column landing - steps) with a red cross (kPlotMark). Transitions with a frame
// outside [0, n) are ignored.
// Size: scale > 0: scale pixels per frame. scale 0: fit about 512 px - n <= 512: an integer
// number of pixels per frame (>= 1, size <= 512); n > 512: one pixel per block of
// ceil(n / 512) x ceil(n / 512) frames, showing the minimum off-diagonal cost of the block so
// cheap transitions stay visible.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "core/format/transition.h"

namespace motex {

struct PlotOptions {
    int scale = 0;   // pixels per frame; 0 = fit about 512 px
};

// PNG bytes. Row i, column j = cost(i, j); a transition is marked at (from, landing - steps).
// Throws UsageError if cost.size() < n * n, n == 0, or the image would exceed 16384 px a side.
std::vector<uint8_t> plot_cost_matrix_png(std::span<const float> cost, uint32_t n,
                                          std::span<const Transition> transitions, const PlotOptions& options = {});

// Where things land in the picture, for callers that annotate it (and the tests).
struct PlotLayout {
    uint32_t frames_per_pixel = 1;   // > 1 only when downsampling (n > 512, scale 0)
    uint32_t pixels_per_frame = 1;   // > 1 only when upscaling
    uint32_t size = 0;               // width == height, in pixels
    // Pixel coordinate of the centre of the cell showing frame f (as row or column).
    uint32_t center(uint32_t f) const { return f / frames_per_pixel * pixels_per_frame + pixels_per_frame / 2; }
};
PlotLayout plot_layout(uint32_t n, const PlotOptions& options = {});

// Colour of transition marks (RGB).
inline constexpr uint8_t kPlotMark[3] = {255, 0, 0};

}   // namespace motex
