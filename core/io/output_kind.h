// What an output path designates, decided before any work so a typo fails fast:
//   x.pc2, x.glb            one file;
//   DIR/ (trailing slash), a name without an extension, or an existing folder
//                           a folder of OBJ frames (frame_00001.obj, ...).
// Any other extension (x.fbx, x.abc, x.obj, x.gltf) is an error naming the supported ones, never
// a silent OBJ folder. A folder whose name has a dot is written with a trailing slash: out.v2/.
#pragma once
#include <string>

namespace motex {

enum class AnimationOutput { Pc2, Glb, ObjFolder };

// Throws UsageError listing what can be written.
AnimationOutput animation_output_kind(const std::string& path);

// Lower-cased extension with its dot ("" when none).
std::string lower_extension(const std::string& path);

}   // namespace motex
