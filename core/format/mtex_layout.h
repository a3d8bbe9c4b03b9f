// The .mtex container's layout, shared by the writer (offline: core/offline/mtex_file.h) and the
// reader (runtime: core/runtime/motion_texture.h), so that neither depends on the other.
//
// Layout (all little-endian, sections 64-byte aligned):
//   header   (40 bytes)
//            0  magic "MOTEXTEX"
//            8  u32 format version (kMtexFormatVersion)
//            12 u32 section count
//            16 u64 file size
//            24 16-byte content hash: XXH3-128 (canonical big-endian bytes) of every byte
//               after the header, i.e. table + sections + padding. Its hex is the texture's
//               version; `tail -c +41 F.mtex | xxh128sum` prints it.
//   table    at 40, per section 24 bytes: u32 id (fourcc, reads as text), u32 reserved (0),
//            u64 offset (from file start), u64 size (unpadded). Padding between sections is 0.
//   sections META (JSON object: "name", "fps", "params", "stats", "frame_count" F,
//                  "vertex_count" V, plus whatever the builder adds)
//            TRIS (u32 x 3T), POS (f32 x 3VF, frame-major), COST (f32 x F^2, row-major),
//            TRNS (20-byte Transition records, sorted by (from, landing)),
//            TIDX (u32 x F+1: transitions of frame f are TRNS[TIDX[f], TIDX[f+1]) ),
//            PLAY (u8 x F, 0 or 1),
//            FOFS (u64 x F+1: frame f's Draco buffer is FDRC[FOFS[f], FOFS[f+1]) ),
//            FDRC (Draco frame buffers, concatenated), TDRC (Draco topology mesh)
//   optional delta frames (core/format/grid_codec.h), all four or none, with META "grid":
//            GKOF (u64 x F+1) + GKEY: frame f on the grid, absolute (a key frame)
//            GDOF (u64 x F+1) + GDLT: grid(f + 1) - grid(f); empty for the last frame
//   optional surface of a glTF source (core/format/surface.h), absent for OBJ / PC2 sources:
//            UV0  (f32 x 2V: TEXCOORD_0 per vertex, the POS vertex order)
//            MATL (JSON, <= 64 KiB: the material document) + MIMG (its images, PNG / JPEG,
//                 concatenated in MATL "images" order; present iff MATL names an image)
//            Added within version 1: older readers ignore them (they play the texture and export
//            a GLB without UVs / material); the content hash, hence the version, covers them.
//   optional node transform of a glTF source (core/format/node_transform.h), absent when it is
//            the identity and for OBJ / PC2 sources:
//            XFRM (f64 x 16: the mesh node's world matrix, column-major, that POS already has
//                 applied; exports take POS back to the mesh's local space with its inverse)
//            Added within version 1 as UV0 was: older readers ignore it (and export world space).
//   Readers ignore sections with unknown ids (room for additions within a version);
//   any change to a known section's meaning bumps the format version.
// See ARCHITECTURE.md for the versioning rules.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace motex {

inline constexpr uint32_t kMtexFormatVersion = 1;

// Constants shared by the writer (core/offline/mtex_file.cpp) and the reader (core/runtime/motion_texture.cpp).
namespace mtex_layout {
inline constexpr char kMagic[8] = {'M', 'O', 'T', 'E', 'X', 'T', 'E', 'X'};
inline constexpr size_t kHeaderSize = 40;
inline constexpr size_t kHashOffset = 24;
inline constexpr size_t kTableEntrySize = 24;
inline constexpr size_t kAlign = 64;
constexpr uint32_t fourcc(const char (&s)[5]) {
    return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
        uint32_t(uint8_t(s[3])) << 24;
}
inline constexpr uint32_t kMeta = fourcc("META"), kTris = fourcc("TRIS"), kPos = fourcc("POS "), kCost = fourcc("COST"),
                          kTrns = fourcc("TRNS"), kTidx = fourcc("TIDX"), kPlay = fourcc("PLAY"),
                          kFofs = fourcc("FOFS"), kFdrc = fourcc("FDRC"), kTdrc = fourcc("TDRC"),
                          kGkof = fourcc("GKOF"), kGkey = fourcc("GKEY"), kGdof = fourcc("GDOF"),
                          kGdlt = fourcc("GDLT"), kUv0 = fourcc("UV0 "), kMatl = fourcc("MATL"), kMimg = fourcc("MIMG"),
                          kXfrm = fourcc("XFRM");
std::string fourcc_name(uint32_t id);   // "POS ", or hex when not printable
}   // namespace mtex_layout

}   // namespace motex
