// OBJ frame folders: one .obj per frame, sorted naturally (1.obj, 2.obj, 10.obj).
#pragma once
#include <string>

#include "core/offline/mesh_sequence.h"

namespace motex {

// Reads every *.obj in `dir` (natural sort). All frames must have the same vertex count and
// faces (faces triangulated). Throws InputError naming the file and line at fault.
MeshSequence read_obj_sequence(const std::string& dir, float fps = 30.0f);
// Reads one OBJ as a single-frame sequence (topology + positions).
MeshSequence read_obj(const std::string& path);
// Same over an OBJ's text in memory (`name` in errors and as the sequence name): for fuzzing.
MeshSequence read_obj_text(const std::string& text, const std::string& name);
// Writes frames as DIR/frame_00001.obj ... (creates DIR).
void write_obj_sequence(const MeshSequence& seq, const std::string& dir);

}   // namespace motex
