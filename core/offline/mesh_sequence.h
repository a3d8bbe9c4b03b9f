// A mesh animation with fixed topology: the input of a motion-texture build and the
// output of synthesis. Frames are stored frame-major, xyz interleaved, float32.
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/format/node_transform.h"
#include "core/format/surface.h"

namespace motex {

struct MeshSequence {
    uint32_t vertex_count = 0;
    uint32_t frame_count = 0;
    float fps = 30.0f;
    std::vector<uint32_t> triangles;   // 3 indices per face, into [0, vertex_count)
    std::vector<float> positions;      // frame_count * vertex_count * 3
    std::string name;                  // e.g. file stem of the source, for messages and metadata
    // A glTF source's surface (core/format/surface.h), carried to the .mtex and GLB exports.
    std::vector<float> uv0{};     // empty, or vertex_count * 2 (TEXCOORD_0)
    SurfaceMaterial material{};   // empty: none
    // A glTF source's node world matrix, already applied to `positions` (which are world space);
    // none for the identity and for OBJ / PC2 sources. Carried to the .mtex (XFRM) for exports
    // in the mesh's local space (README "Blender").
    std::optional<NodeMatrix> node_transform{};

    const float* frame(uint32_t f) const { return positions.data() + size_t(f) * vertex_count * 3; }
    float* frame(uint32_t f) { return positions.data() + size_t(f) * vertex_count * 3; }
    std::span<const float> frame_span(uint32_t f) const { return {frame(f), size_t(vertex_count) * 3}; }
    size_t floats_per_frame() const { return size_t(vertex_count) * 3; }
};

// Checks sizes, index ranges, that every coordinate is finite, and the surface (UVs, material).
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
