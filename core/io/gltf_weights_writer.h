// GLB export that scales with the clip, not with the output (issue 12): the source frames (the
// basis) are morph targets, the output is an animation of their weights.
//
//   mesh:      POSITION = source frame 0 (the base), indices = the topology (u16 when it fits);
//              morph target t = source frame t + 1, as POSITION displacement (p[t+1] - p[0]) / s_t
//              (and NORMAL displacement, below); every source frame but the base has a target,
//              none is skipped, so target index = source frame - 1 always. mesh.weights all 0,
//              mesh.extras.targetNames "frame_1" ... (three.js' morphTargetDictionary).
//   animation: one weights channel, LINEAR, key k at float(k) / fps = output frame k; key k's
//              weights are frame k's terms (core/runtime/frame_terms.h) without the base frame's (implicit:
//              the weights sum to 1, so frame = p[0] + sum w_f (p[f] - p[0])), each times its
//              target's s_t. At most 4 non-zero weights per key; the output accessor is sparse
//              (only those) unless told dense.
//   normals:   the .mtex stores no normals, so smooth vertex normals (area-weighted face
//              normals) are computed per source frame: NORMAL = frame 0's (float, unit), targets
//              hold the differences n[t+1] - n[0] as normalized int8 (KHR_mesh_quantization,
//              required; 4 bytes per vertex, a third of float's) divided by s_t, the smallest power of
//              two >= their largest component (so they fill [-1, 1]; at most 2). Positions stay
//              float and exact: s_t is a power of two, so w s_t x d / s_t = w x d exactly; without
//              normals (or with float_normals) every s_t is 1. The scales are in
//              asset.extras.motex.target_scales. A blend of normals is not exactly the blended
//              shape's normal (three.js renormalizes). GlbOptions::normals = false leaves them out
//              (about a quarter smaller; three.js then shades flat, from the morphed positions).
//   surface:   a glTF source's TEXCOORD_0 (float VEC2 on the base primitive; morph targets do
//              not move UVs) and its material, textures, samplers and images (each image one
//              buffer view, written once), as the .mtex carries them (core/format/surface.h).
#pragma once
#include <cstddef>   // before core/runtime/frame_terms.h, which uses size_t without including it
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>

#include "core/format/node_transform.h"
#include "core/runtime/frame_terms.h"
#include "core/offline/mesh_sequence.h"
#include "core/runtime/motion_texture.h"

namespace motex {

// three.js (r15x+) keeps morph targets in one WebGL2 texture array: 2,048 layers on common GPUs
// (past that it draws nothing, silently). A basis larger than this is refused, not written.
inline constexpr uint32_t kMaxGlbSourceFrames = 2048;

struct GlbOptions {
    std::string name;             // mesh and node name ("": the texture's or sequence's)
    float fps = 0;                // key k at k / fps (0: the texture's or sequence's)
    bool normals = true;          // NORMAL on the base and in every target
    bool float_normals = false;   // normal targets as float deltas, scales 1 (3x their int8 size)
    bool sparse_weights = true;   // weights output as a sparse accessor (false: dense keys x targets)
    // The node's "matrix" (a glTF source's node transform, when the positions are in the mesh's
    // local space: core/io/base_mesh.h); none: no transform, the positions are world space.
    std::optional<NodeMatrix> node_matrix{};
};

// A basis: frame_count frames of vertex_count xyz floats, frame-major, and its faces.
struct GlbBasis {
    const float* positions = nullptr;
    uint32_t frame_count = 0, vertex_count = 0;
    std::span<const uint32_t> triangles;
    std::string name;
    float fps = 30;
    std::string version;                              // written to asset.extras.motex ("" : none)
    std::span<const float> uv0{};                     // empty, or vertex_count * 2 (TEXCOORD_0)
    const nlohmann::json* material = nullptr;         // a material document (surface.h), or none
    std::vector<std::span<const uint8_t>> images{};   // its images, in its "images" order
};

// One key per element of `frames`. Throws UsageError for: no frames, no faces, more than
// kMaxGlbSourceFrames source frames, terms that are not 1..4 distinct ascending frames of the
// basis with finite weights (|w| <= 1e30), a file over 4 GiB, UVs or a material that
// surface.h's checks refuse.
std::vector<uint8_t> weights_glb(const GlbBasis& basis, std::span<const FrameTerms> frames,
                                 const GlbOptions& options = {});
std::vector<uint8_t> weights_glb(const MotionTexture& tex, std::span<const FrameTerms> frames,
                                 const GlbOptions& options = {});
void write_weights_glb(const std::string& path, const MotionTexture& tex, std::span<const FrameTerms> frames,
                       const GlbOptions& options = {});

// A plain sequence (no basis known): its own frames are the basis and key k plays frame k
// (one target per frame, so at most kMaxGlbSourceFrames frames). What save_animation writes.
std::vector<uint8_t> glb_bytes(const MeshSequence& seq, const GlbOptions& options = {});
void write_glb(const MeshSequence& seq, const std::string& path, const GlbOptions& options = {});

}   // namespace motex
