// The base mesh a synthesized PC2 applies to (Blender's Mesh Cache modifier, 3ds Max Point
// Cache): the texture's faces and one source frame's positions, in the texture's vertex order,
// the order of every PC2 `motex synth` writes, and in the same space as the PC2
// (core/io/export_space.h: by default the mesh's local space, the inverse of a glTF source's
// node transform applied; the same as world space without one).
//   OBJ: v (and vt when the texture has UV0: one per vertex, v flipped to OBJ's bottom-left
//        origin, faces `f a/a b/b c/c`), no normals or material; the object needs no transform
//        in world space, the node matrix (in the comment) in local space.
//   GLB: one mesh (POSITION, NORMAL, TEXCOORD_0 and the material when the texture has them),
//        no morph targets or animation; in local space the node matrix on its node, so a glTF
//        importer's object carries the transform and its mesh data is the PC2's space.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/io/export_space.h"
#include "core/runtime/motion_texture.h"

namespace motex {

// The OBJ text: a comment block (name, frames, fps, space, how the PC2 lines up), `o`, v, vt, f.
// Throws UsageError when `frame` is not a source frame.
std::string base_obj_text(const MotionTexture& texture, uint32_t frame = 0, ExportSpace space = ExportSpace::Local);
// The GLB bytes (core/io/gltf_weights_writer.h with a one-frame basis). Same errors.
std::vector<uint8_t> base_glb_bytes(const MotionTexture& texture, uint32_t frame = 0,
                                    ExportSpace space = ExportSpace::Local);
// Writes one of them to `path` atomically, by its extension: .obj or .glb (any other is a
// UsageError naming them).
void write_base_mesh(const MotionTexture& texture, const std::string& path, uint32_t frame = 0,
                     ExportSpace space = ExportSpace::Local);

}   // namespace motex
