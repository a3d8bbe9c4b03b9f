// Delta frames: positions on one integer grid for the whole texture, sent as a key frame
// (absolute grid coordinates) followed by frame-to-frame differences.
//
// Why: consecutive frames of an animation are close, and on a fixed grid their difference is
// a small integer vector that Draco's entropy coder packs into a third of the bits of an
// absolute frame (bench/bench_compression). Because both sides add exact integers, a client's
// reconstruction never drifts: after any path through the texture, transitions included, it
// holds exactly quantize(frame). A key frame, which any stream starts with, lets a client join
// at any cursor.
//
// Every delta the daemon sends is pre-encoded: source frame f -> f + 1 at build time (.mtex
// sections GKOF/GKEY/GDOF/GDLT), the steps of a transition when the MorphCache synthesizes it.
// Payloads are Draco point clouds with one int32 xyz POSITION attribute, no quantization, in
// topology vertex order, so any Draco decoder reads them (three.js DRACOLoader gives floats
// holding the exact integers).
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

namespace motex {

// A uniform grid: position = origin + step * q, q an integer triple.
struct Grid {
    float origin[3] = {0, 0, 0};
    double step = 0;   // > 0 when valid

    bool valid() const { return step > 0; }
    bool operator==(const Grid&) const = default;
    // Largest distance from a position to its grid point: half a cell's diagonal.
    double max_error() const;
    // q = round((p - origin) / step), computed in double so every machine gets the same q.
    void quantize(const float* positions, uint32_t vertex_count, int32_t* out) const;
    void dequantize(const int32_t* q, uint32_t vertex_count, float* out) const;

    nlohmann::json to_json() const;                   // {"origin": [x, y, z], "step": s, "max_error": e}
    static Grid from_json(const nlohmann::json& j);   // throws std::runtime_error when malformed
};

// The grid for a clip: origin at its bounding-box minimum, step so that every vertex is within
// `relative_error` * `diagonal` of its grid point. relative_error must be > 0.
Grid grid_for(const float bbox_min[3], double diagonal, double relative_error);

// Draco point cloud of int32 xyz triples, sequential encoding (order kept), `speed` 0..10.
std::vector<uint8_t> encode_grid_frame(const int32_t* q, uint32_t vertex_count, int speed = 5);
// `b - a`, encoded.
std::vector<uint8_t> encode_grid_delta(const int32_t* a, const int32_t* b, uint32_t vertex_count, int speed = 5);
// Decodes either kind; throws std::runtime_error on bad data or a vertex count other than expected.
std::vector<int32_t> decode_grid_frame(std::span<const uint8_t> draco, uint32_t vertex_count);

// A client's reconstruction state: apply a key or a delta, read positions.
class GridReconstructor {
public:
    GridReconstructor(const Grid& grid, uint32_t vertex_count) : grid_(grid), vertex_count_(vertex_count) {}
    void key(std::span<const uint8_t> draco);
    // Throws std::runtime_error if no key frame came first.
    void delta(std::span<const uint8_t> draco);
    bool has_key() const { return !q_.empty(); }
    const std::vector<int32_t>& grid_positions() const { return q_; }
    std::vector<float> positions() const;

private:
    Grid grid_;
    uint32_t vertex_count_;
    std::vector<int32_t> q_;
};

}   // namespace motex
