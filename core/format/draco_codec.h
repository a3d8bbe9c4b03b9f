// Draco encoding of frames and topology. Frames are point clouds of positions only, in the
// topology's vertex order (sequential encoding keeps order), so a client keeps one index
// buffer from the topology mesh and only receives positions per frame.
//
// Why sequential and not edgebreaker: edgebreaker is smaller per frame (parallelogram
// prediction) but it reorders vertices, and every frame would carry connectivity again;
// a stream of position-only point clouds in one fixed order is what lets clients reuse a
// single index buffer. bench/bench_compression measures both.
//
// Quantization: Draco quantizes all three axes on one grid whose range is the LARGEST extent
// of the frame's bounding box, so the per-axis error is <= max_extent / 2^(bits+1)
// (half a step of max_extent / (2^bits - 1)); the header promise below is the looser
// max_extent / 2^bits. Each frame gets its own grid (its own bbox).
//
// All functions are thread-safe: each call builds its own Draco encoder/decoder.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

namespace motex {

struct DracoSettings {
    int quantization_bits = 14;   // position quantization 1..30; error <= range / 2^bits per axis
                                  // (range = largest bbox extent); 0 = no quantization (lossless)
    int speed = 5;                // Draco encoder speed 0 (best) .. 10 (fastest)
};

// Positions (vertex_count xyz float32) -> Draco point cloud, sequential encoding, order kept.
// vertex_count may be 0 (a valid, empty point cloud).
std::vector<uint8_t> encode_frame(const float* positions, uint32_t vertex_count, const DracoSettings& s);
// Faces + positions -> Draco mesh, sequential encoding (keeps vertex and face order).
// Every vertex is kept, referenced by a face or not, and degenerate faces are kept as given.
// With no faces it writes a point cloud (Draco cannot decode a face-less mesh).
std::vector<uint8_t> encode_topology(const float* positions, uint32_t vertex_count, std::span<const uint32_t> triangles,
                                     const DracoSettings& s);

// Analysis only (bench): the same mesh with edgebreaker connectivity coding. Smaller, but the
// decoded vertex order differs from the input (and isolated vertices may be dropped).
std::vector<uint8_t> encode_mesh_edgebreaker(const float* positions, uint32_t vertex_count,
                                             std::span<const uint32_t> triangles, const DracoSettings& s);

// Integer xyz triples (grid coordinates or their differences, core/format/grid_codec.h) -> Draco point
// cloud with one DT_INT32 POSITION attribute, not quantized (lossless), sequential, order kept.
std::vector<uint8_t> encode_int_frame(const int32_t* values, uint32_t vertex_count, int speed);

// Decoders (used by tests, the CLI client and analysis). Throw std::runtime_error on bad data.
// They refuse buffers claiming more than 2^22 points or 2^23 faces before decoding, since
// Draco allocates whatever a (corrupt) count asks for.
std::vector<float> decode_positions(std::span<const uint8_t> draco);         // point cloud or mesh
std::vector<int32_t> decode_int_positions(std::span<const uint8_t> draco);   // exact integers
struct DecodedMesh {
    std::vector<float> positions;
    std::vector<uint32_t> triangles;
};
DecodedMesh decode_mesh(std::span<const uint8_t> draco);   // a point cloud decodes with no faces

}   // namespace motex
