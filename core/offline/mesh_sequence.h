// A mesh animation with fixed topology: the input of a motion-texture build and the
// output of synthesis. Frames are stored frame-major, xyz interleaved, float32.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace motex {

struct MeshSequence {
    uint32_t vertex_count = 0;
    uint32_t frame_count = 0;
    float fps = 30.0f;
    std::vector<uint32_t> triangles;   // 3 indices per face, into [0, vertex_count)
    std::vector<float> positions;      // frame_count * vertex_count * 3
    std::string name;                  // e.g. file stem of the source, for messages and metadata

    const float* frame(uint32_t f) const { return positions.data() + size_t(f) * vertex_count * 3; }
    float* frame(uint32_t f) { return positions.data() + size_t(f) * vertex_count * 3; }
    std::span<const float> frame_span(uint32_t f) const { return {frame(f), size_t(vertex_count) * 3}; }
    size_t floats_per_frame() const { return size_t(vertex_count) * 3; }
};

// Checks sizes, index ranges and that every coordinate is finite.
// Throws InputError naming `source` (and the frame / face at fault).
void validate(const MeshSequence& seq, const std::string& source);

// Axis-aligned bounds over all frames, and their diagonal length.
struct Bounds {
    float min[3];
    float max[3];
    float diagonal() const;
};
Bounds bounds(const MeshSequence& seq);

}   // namespace motex
