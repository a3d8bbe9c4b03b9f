// The base mesh a synthesized PC2 applies to (Blender's Mesh Cache modifier, 3ds Max Point
// Cache): the texture's faces and one source frame's positions, as one OBJ whose vertices are
// in the texture's vertex order, the order of every PC2 `motex synth` writes. Positions are in
// the same space as the PC2's (for a glTF source: the node's world transform already applied,
// core/io/gltf_morph.cpp), so the pair needs no object transform. The .mtex stores no UVs,
// normals or materials: the OBJ has `v` and `f` lines only.
#pragma once
#include <cstdint>
#include <string>

#include "core/runtime/motion_texture.h"

namespace motex {

// The OBJ text: a comment block (name, frames, fps, how the PC2 lines up), `o`, then v and f.
// Throws UsageError when `frame` is not a source frame.
std::string base_obj_text(const MotionTexture& texture, uint32_t frame = 0);
// Writes it to `path` atomically (core/offline/atomic_file.h).
void write_base_obj(const MotionTexture& texture, const std::string& path, uint32_t frame = 0);

}   // namespace motex
