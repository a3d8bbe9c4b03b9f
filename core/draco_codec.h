// Draco encoding of frames and topology. Frames are point clouds of positions only, in the
// topology's vertex order (sequential encoding keeps order), so a client keeps one index
// buffer from the topology mesh and only receives positions per frame.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

namespace motex {

struct DracoSettings {
    int quantization_bits = 14;   // position quantization; error <= range / 2^bits per axis
    int speed = 5;                // Draco encoder speed 0 (best) .. 10 (fastest)
};

// Positions (vertex_count xyz float32) -> Draco point cloud, sequential encoding, order kept.
std::vector<uint8_t> encode_frame(const float* positions, uint32_t vertex_count, const DracoSettings& s);
// Faces + positions -> Draco mesh, sequential encoding (keeps vertex and face order).
std::vector<uint8_t> encode_topology(const float* positions, uint32_t vertex_count,
                                     std::span<const uint32_t> triangles, const DracoSettings& s);

// Decoders (used by tests, the CLI client and analysis). Throw std::runtime_error on bad data.
std::vector<float> decode_positions(std::span<const uint8_t> draco);   // point cloud or mesh
struct DecodedMesh { std::vector<float> positions; std::vector<uint32_t> triangles; };
DecodedMesh decode_mesh(std::span<const uint8_t> draco);

}  // namespace motex
