// Picks a reader by what INPUT is: a folder of OBJ frames, a .pc2 (+ topology OBJ), a .gltf/.glb.
#pragma once
#include <string>

#include "core/mesh_sequence.h"

namespace motex {

struct LoadOptions {
    float fps = 30.0f;          // frame rate of OBJ/PC2 input, sampling rate of glTF
    std::string topology;       // base OBJ for PC2 input
};

MeshSequence load_animation(const std::string& input, const LoadOptions& options);

// Writes by extension: .pc2, .glb, or otherwise a folder of OBJ frames.
void save_animation(const MeshSequence& seq, const std::string& output);

}  // namespace motex
