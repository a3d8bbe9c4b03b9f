#include "core/format/grid_codec.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/format/draco_codec.h"

namespace motex {

double Grid::max_error() const { return 0.5 * step * std::sqrt(3.0); }

void Grid::quantize(const float* p, uint32_t vertex_count, int32_t* out) const {
    const double inv = 1.0 / step;
    constexpr double kLimit = double(std::numeric_limits<int32_t>::max());
    for (size_t i = 0, n = size_t(vertex_count) * 3; i < n; ++i) {
        const double q = std::nearbyint((double(p[i]) - double(origin[i % 3])) * inv);
        // Synthesized frames can leave the source's box a little; never by 2^31 cells, but a
        // clamp keeps a pathological input from being undefined behaviour.
        out[i] = int32_t(std::fmax(-kLimit, std::fmin(kLimit, q)));
    }
}

void Grid::dequantize(const int32_t* q, uint32_t vertex_count, float* out) const {
    for (size_t i = 0, n = size_t(vertex_count) * 3; i < n; ++i)
        out[i] = float(double(origin[i % 3]) + step * double(q[i]));
}

nlohmann::json Grid::to_json() const {
    return {{"origin", {origin[0], origin[1], origin[2]}}, {"step", step}, {"max_error", max_error()}};
}

Grid Grid::from_json(const nlohmann::json& j) {
    Grid g;
    if (!j.is_object() || !j.contains("origin") || !j["origin"].is_array() || j["origin"].size() != 3 ||
        !j.contains("step") || !j["step"].is_number())
        throw std::runtime_error("grid must be {\"origin\": [x, y, z], \"step\": s}");
    for (int c = 0; c < 3; ++c) {
        if (!j["origin"][c].is_number()) throw std::runtime_error("grid origin must hold 3 numbers");
        g.origin[c] = j["origin"][c].get<float>();
        if (!std::isfinite(g.origin[c])) throw std::runtime_error("grid origin is not finite");
    }
    g.step = j["step"].get<double>();
    if (!std::isfinite(g.step) || g.step <= 0) throw std::runtime_error("grid step must be a positive number");
    return g;
}

Grid grid_for(const float bbox_min[3], double diagonal, double relative_error) {
    if (!(relative_error > 0)) throw std::invalid_argument("grid error must be > 0");
    Grid g;
    for (int c = 0; c < 3; ++c) g.origin[c] = bbox_min[c];
    // max_error = step * sqrt(3) / 2 <= relative_error * diagonal. A static clip (diagonal 0)
    // still needs a usable step.
    const double d = diagonal > 0 ? diagonal : 1.0;
    g.step = 2.0 * relative_error * d / std::sqrt(3.0);
    return g;
}

std::vector<uint8_t> encode_grid_frame(const int32_t* q, uint32_t vertex_count, int speed) {
    return encode_int_frame(q, vertex_count, speed);
}

std::vector<uint8_t> encode_grid_delta(const int32_t* a, const int32_t* b, uint32_t vertex_count, int speed) {
    std::vector<int32_t> d(size_t(vertex_count) * 3);
    for (size_t i = 0; i < d.size(); ++i) d[i] = int32_t(uint32_t(b[i]) - uint32_t(a[i]));   // wraps, never UB
    return encode_int_frame(d.data(), vertex_count, speed);
}

std::vector<int32_t> decode_grid_frame(std::span<const uint8_t> draco, uint32_t vertex_count) {
    std::vector<int32_t> q = decode_int_positions(draco);
    if (q.size() != size_t(vertex_count) * 3)
        throw std::runtime_error("grid frame holds " + std::to_string(q.size() / 3) + " vertices, expected " +
                                 std::to_string(vertex_count));
    return q;
}

void GridReconstructor::key(std::span<const uint8_t> draco) { q_ = decode_grid_frame(draco, vertex_count_); }

void GridReconstructor::delta(std::span<const uint8_t> draco) {
    if (q_.empty()) throw std::runtime_error("delta frame before any key frame");
    const std::vector<int32_t> d = decode_grid_frame(draco, vertex_count_);
    for (size_t i = 0; i < q_.size(); ++i) q_[i] = int32_t(uint32_t(q_[i]) + uint32_t(d[i]));
}

std::vector<float> GridReconstructor::positions() const {
    std::vector<float> out(q_.size());
    grid_.dequantize(q_.data(), vertex_count_, out.data());
    return out;
}

}   // namespace motex
