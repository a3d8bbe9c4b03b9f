// Cost-matrix heatmap as PNG (see plot.h for what the picture shows).
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC   // private copy: no clash with libstb or other users
#define STBI_WRITE_NO_STDIO
#include <stb/stb_image_write.h>

#include "core/tools/plot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/format/error.h"

namespace motex {

namespace {

constexpr uint32_t kTarget = 512;
constexpr uint32_t kMaxSize = 16384;

// Viridis, sampled at 9 points.
constexpr uint8_t kViridis[9][3] = {{68, 1, 84},    {71, 44, 122}, {59, 81, 139},  {44, 113, 142}, {33, 144, 141},
                                    {39, 173, 129}, {92, 200, 99}, {170, 220, 50}, {253, 231, 37}};

void colour(double t, uint8_t* rgb) {
    t = std::clamp(t, 0.0, 1.0) * 8.0;
    const int k = std::min(7, int(t));
    const double w = t - k;
    for (int c = 0; c < 3; ++c) rgb[c] = uint8_t(std::lround(kViridis[k][c] * (1.0 - w) + kViridis[k + 1][c] * w));
}

// 1st and 99th percentiles of the finite, positive off-diagonal values (sampled for big n).
std::pair<double, double> percentile_range(std::span<const float> cost, uint32_t n) {
    std::vector<float> v;
    const size_t total = size_t(n) * n;
    const size_t stride = std::max<size_t>(1, total / 2000000) | 1;   // odd: avoids aliasing with rows
    v.reserve(total / stride + 1);
    for (size_t idx = 0; idx < total; idx += stride) {
        if (idx / n == idx % n) continue;
        const float c = cost[idx];
        if (std::isfinite(c) && c > 0) v.push_back(c);
    }
    if (v.empty()) return {0.0, 0.0};
    auto at = [&](double q) {
        const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
        std::nth_element(v.begin(), v.begin() + ptrdiff_t(k), v.end());
        return double(v[k]);
    };
    const double lo = at(0.01), hi = at(0.99);
    return {lo, hi};
}

}   // namespace

PlotLayout plot_layout(uint32_t n, const PlotOptions& options) {
    PlotLayout l;
    if (n == 0) return l;
    if (options.scale > 0) {
        l.pixels_per_frame = uint32_t(options.scale);
    } else if (n <= kTarget) {
        l.pixels_per_frame = std::max<uint32_t>(1, kTarget / n);
    } else {
        l.frames_per_pixel = (n + kTarget - 1) / kTarget;
    }
    const uint64_t cells = (uint64_t(n) + l.frames_per_pixel - 1) / l.frames_per_pixel;
    const uint64_t size = cells * l.pixels_per_frame;
    l.size = uint32_t(std::min<uint64_t>(size, std::numeric_limits<uint32_t>::max()));
    return l;
}

std::vector<uint8_t> plot_cost_matrix_png(std::span<const float> cost, uint32_t n,
                                          std::span<const Transition> transitions, const PlotOptions& options) {
    if (n == 0) throw UsageError("plot: empty cost matrix");
    if (cost.size() < size_t(n) * n)
        throw UsageError("plot: cost matrix has " + std::to_string(cost.size()) + " values, need " +
                         std::to_string(size_t(n) * n));
    const PlotLayout layout = plot_layout(n, options);
    if (layout.size > kMaxSize)
        throw UsageError("plot: image would be " + std::to_string(layout.size) + " px wide (max " +
                         std::to_string(kMaxSize) + "); use a smaller scale");
    const uint32_t k = layout.frames_per_pixel, s = layout.pixels_per_frame;
    const uint32_t cells = (n + k - 1) / k;

    // Cell values: the cost itself, or the block minimum (off-diagonal entries; NaN ignored).
    std::vector<float> cell(size_t(cells) * cells, std::numeric_limits<float>::infinity());
    for (uint32_t i = 0; i < n; ++i) {
        const float* row = cost.data() + size_t(i) * n;
        float* out = cell.data() + size_t(i / k) * cells;
        for (uint32_t j = 0; j < n; ++j) {
            const float c = row[j];
            if ((i == j && k > 1) || std::isnan(c)) continue;
            float& o = out[j / k];
            o = std::min(o, c);
        }
    }

    // A diagonal cell holding only the diagonal entry (last cell when n % k == 1) shows 0.
    for (uint32_t r = 0; r < cells; ++r)
        if (std::isinf(cell[size_t(r) * cells + r]) && (r + 1) * k > n && r * k + 1 == n)
            cell[size_t(r) * cells + r] = 0;

    // Not a structured binding: clang 14 (the sanitizer/fuzz builds) cannot capture one in a lambda.
    const auto range = percentile_range(cost, n);
    const double lo_raw = range.first, hi = range.second;
    const double lo = lo_raw > 0 ? lo_raw : hi * 1e-6;
    const double log_lo = lo > 0 ? std::log(lo) : 0.0;
    const double log_span = (hi > lo && lo > 0) ? std::log(hi) - log_lo : 0.0;
    auto shade = [&](float c) {
        if (!(c > 0)) return 0.0;   // zero (diagonal) and negative: darkest
        if (std::isinf(c)) return 1.0;
        if (log_span <= 0) return hi > 0 && double(c) >= hi ? 0.5 : 0.0;
        return (std::log(double(c)) - log_lo) / log_span;
    };

    const uint32_t w = layout.size;
    std::vector<uint8_t> rgb(size_t(w) * w * 3);
    std::vector<uint8_t> line(size_t(w) * 3);
    for (uint32_t r = 0; r < cells; ++r) {
        for (uint32_t c = 0; c < cells; ++c) {
            uint8_t px[3];
            colour(shade(cell[size_t(r) * cells + c]), px);
            for (uint32_t x = 0; x < s; ++x) std::copy(px, px + 3, &line[(size_t(c) * s + x) * 3]);
        }
        for (uint32_t y = 0; y < s; ++y)
            std::copy(line.begin(), line.end(), rgb.begin() + ptrdiff_t((size_t(r) * s + y) * w * 3));
    }

    // Transition marks: a cross centred on the cell, arms long enough to see when scaled down.
    const int arm = int(std::max<uint32_t>(2, s));
    const int half_thick = int(s / 8);
    auto put = [&](int x, int y) {
        if (x < 0 || y < 0 || x >= int(w) || y >= int(w)) return;
        std::copy(kPlotMark, kPlotMark + 3, &rgb[(size_t(y) * w + size_t(x)) * 3]);
    };
    for (const Transition& t : transitions) {
        if (t.from >= n || t.landing >= n) continue;
        // The matrix entry that chose it: `from` matched with the frame `steps` before the landing.
        const uint32_t match = t.landing >= t.steps ? t.landing - t.steps : 0;
        const int cx = int(layout.center(match)), cy = int(layout.center(t.from));
        for (int d = -arm; d <= arm; ++d)
            for (int e = -half_thick; e <= half_thick; ++e) {
                put(cx + d, cy + e);
                put(cx + e, cy + d);
            }
    }

    std::vector<uint8_t> png;
    auto sink = [](void* ctx, void* data, int size) {
        auto* out = static_cast<std::vector<uint8_t>*>(ctx);
        const auto* b = static_cast<const uint8_t*>(data);
        out->insert(out->end(), b, b + size);
    };
    if (!stbi_write_png_to_func(sink, &png, int(w), int(w), 3, rgb.data(), int(w * 3)) || png.empty())
        throw std::runtime_error("plot: PNG encoding failed");
    return png;
}

}   // namespace motex
