// The .mtex container: writing it. Reading is MotionTexture::open.
//
// Layout (all little-endian, sections 64-byte aligned):
//   header   magic "MOTEXTEX", u32 format version, u32 section count, u64 file size,
//            16-byte content hash (XXH3-128 of every byte after the header)
//   table    per section: u32 id, u32 reserved, u64 offset, u64 size
//   sections META (JSON), TRIS (u32 x 3F), POS (f32 x 3VN), COST (f32 x N^2),
//            TRNS (Transition records), TIDX (u32 x N+1), PLAY (u8 x N),
//            FOFS (u64 x N+1), FDRC (Draco frame buffers), TDRC (Draco topology mesh)
// See ARCHITECTURE.md for the versioning rules.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/transition.h"

namespace motex {

inline constexpr uint32_t kMtexFormatVersion = 1;

// Everything a .mtex holds, owned, before serialization.
struct MtexContents {
    nlohmann::json metadata;              // must hold "name", "fps", build "params" and "stats"
    uint32_t frame_count = 0;
    uint32_t vertex_count = 0;
    float fps = 30;
    std::vector<uint32_t> triangles;
    std::vector<float> positions;         // frame_count * vertex_count * 3
    std::vector<float> cost;              // frame_count^2
    std::vector<Transition> transitions;  // any order; serialization sorts by (from, landing)
    std::vector<uint8_t> playable;        // frame_count
    std::vector<std::vector<uint8_t>> encoded_frames;   // frame_count Draco buffers
    std::vector<uint8_t> encoded_topology;
};

std::vector<uint8_t> serialize_mtex(const MtexContents& contents);
// Writes atomically: to PATH.tmp-XXXX in the same directory, fsync, rename. Throws std::runtime_error.
void write_file_atomic(const std::string& path, std::span<const uint8_t> bytes);

}  // namespace motex
