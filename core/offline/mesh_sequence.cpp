#include "core/offline/mesh_sequence.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/format/error.h"

namespace motex {

void validate(const MeshSequence& seq, const std::string& source) {
    if (seq.vertex_count == 0) throw InputError(source, "", "no vertices");
    if (seq.frame_count < 2)
        throw InputError(source, "", "need at least 2 frames, got " + std::to_string(seq.frame_count));
    if (seq.positions.size() != size_t(seq.frame_count) * seq.vertex_count * 3)
        throw InputError(source, "", "position buffer size does not match frames x vertices");
    if (seq.triangles.size() % 3 != 0) throw InputError(source, "", "triangle index count is not a multiple of 3");
    if (!(seq.fps > 0.0f) || !std::isfinite(seq.fps)) throw InputError(source, "", "fps must be a positive number");
    for (size_t i = 0; i < seq.triangles.size(); ++i)
        if (seq.triangles[i] >= seq.vertex_count)
            throw InputError(source, "face " + std::to_string(i / 3),
                             "vertex index " + std::to_string(seq.triangles[i]) + " out of range (" +
                                 std::to_string(seq.vertex_count) + " vertices)");
    const size_t per_frame = seq.floats_per_frame();
    for (size_t i = 0; i < seq.positions.size(); ++i)
        if (!std::isfinite(seq.positions[i]))
            throw InputError(source, "frame " + std::to_string(i / per_frame),
                             "non-finite coordinate at vertex " + std::to_string((i % per_frame) / 3));
    if (!seq.uv0.empty() && seq.uv0.size() != size_t(seq.vertex_count) * 2)
        throw InputError(source, "TEXCOORD_0",
                         std::to_string(seq.uv0.size() / 2) + " texture coordinates for " +
                             std::to_string(seq.vertex_count) + " vertices");
    if (const std::string e = texcoord_problem(seq.uv0); !e.empty()) throw InputError(source, "TEXCOORD_0", e);
    if (!seq.material.empty())
        if (const std::string e = material_problem(seq.material.doc, seq.material.image_spans()); !e.empty())
            throw InputError(source, "material", e);
    if (seq.node_transform)
        if (const std::string e = node_matrix_problem(*seq.node_transform); !e.empty())
            throw InputError(source, "node transform", "the mesh node's world matrix " + e);
}

float Bounds::diagonal() const {
    double s = 0;
    for (int k = 0; k < 3; ++k) s += double(max[k] - min[k]) * double(max[k] - min[k]);
    return float(std::sqrt(s));
}

Bounds bounds(const MeshSequence& seq) {
    Bounds b;
    for (int k = 0; k < 3; ++k) {
        b.min[k] = std::numeric_limits<float>::max();
        b.max[k] = std::numeric_limits<float>::lowest();
    }
    for (size_t i = 0; i < seq.positions.size(); ++i) {
        int k = int(i % 3);
        b.min[k] = std::min(b.min[k], seq.positions[i]);
        b.max[k] = std::max(b.max[k], seq.positions[i]);
    }
    return b;
}

}   // namespace motex
