// The .mtex container: writing it. Reading is MotionTexture::open.
//
// The layout (sections, offsets, versioning) is core/format/mtex_layout.h.
// See ARCHITECTURE.md for the versioning rules.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/offline/atomic_file.h"
#include "core/format/mtex_layout.h"
#include "core/format/node_transform.h"
#include "core/format/surface.h"
#include "core/format/transition.h"

namespace motex {

// Everything a .mtex holds, owned, before serialization. Every member has a default (`{}` at the
// least), so the build can name the members it has at hand in a designated initializer.
struct MtexContents {
    nlohmann::json metadata{};   // must hold "name", "fps", build "params" and "stats"
    uint32_t frame_count = 0;
    uint32_t vertex_count = 0;
    float fps = 30;
    std::vector<uint32_t> triangles;
    std::vector<float> positions;                       // frame_count * vertex_count * 3
    std::vector<float> cost;                            // frame_count^2
    std::vector<Transition> transitions;                // any order; serialization sorts by (from, landing)
    std::vector<uint8_t> playable;                      // frame_count
    std::vector<std::vector<uint8_t>> encoded_frames;   // frame_count Draco buffers
    std::vector<uint8_t> encoded_topology{};
    // Delta frames: both empty (no grid), or frame_count buffers each, and metadata "grid".
    std::vector<std::vector<uint8_t>> grid_keys{};    // frame f, absolute grid coordinates
    std::vector<std::vector<uint8_t>> grid_steps{};   // f -> f + 1 (the last one empty)
    // A glTF source's surface (sections UV0, MATL, MIMG): empty for OBJ / PC2 sources.
    std::vector<float> uv0{};     // empty or vertex_count * 2
    SurfaceMaterial material{};   // empty: no MATL
    // A glTF source's node world matrix, already applied to `positions` (section XFRM): none
    // for the identity and for OBJ / PC2 sources.
    std::optional<NodeMatrix> node_transform{};
};

// Throws UsageError when the contents are inconsistent (sizes, ranges, missing metadata).
// META's "fps", "frame_count" and "vertex_count" are taken from the struct fields.
std::vector<uint8_t> serialize_mtex(const MtexContents& contents);

}   // namespace motex
