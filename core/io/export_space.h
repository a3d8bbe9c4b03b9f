// Which space an export's positions are in (issue 16). A texture's frames are world space: a
// glTF source's node transform is applied when it is built (core/io/gltf_morph.cpp) and kept in
// section XFRM (core/format/node_transform.h). The Blender workflow wants the mesh's local
// space, the transform on the object, as Blender's glTF importer sets it up (README "Blender"):
//   Local  the inverse of the texture's node transform applied (the default of `motex synth`
//          to .pc2 / OBJ frames and `motex export-base`);
//   World  the texture's positions as they are (what every HTTP stream and libmotex serve).
// A texture without XFRM (OBJ / PC2 source, identity node) has local = world, byte for byte.
#pragma once
#include <span>
#include <string>

#include "core/runtime/motion_texture.h"

namespace motex {

enum class ExportSpace { Local, World };

// "local" / "world"; anything else is a UsageError naming both.
ExportSpace parse_export_space(const std::string& name);
const char* to_string(ExportSpace space);

// True when positions in `space` differ from the texture's (Local with an XFRM).
bool transforms_positions(const MotionTexture& texture, ExportSpace space);

// World-space xyz triples of `texture`'s vertices, taken to `space` in place (in double, one
// rounding). Throws UsageError when a local coordinate is not a finite float.
void to_export_space(const MotionTexture& texture, ExportSpace space, std::span<float> xyz);

}   // namespace motex
