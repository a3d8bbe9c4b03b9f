// Picks a reader by what INPUT is: a folder of OBJ frames, a .pc2 (+ topology OBJ), a .gltf/.glb.
#pragma once
#include <string>

#include "core/io/load_limits.h"
#include "core/offline/mesh_sequence.h"

namespace motex {

struct LoadOptions {
    float fps = 30.0f;      // frame rate of OBJ/PC2 input, sampling rate of glTF
    std::string topology;   // base OBJ for PC2 input
    LoadLimits limits;      // checked before the big allocations (glTF) and after loading
};

// Throws InputError for bad input, including input beyond `options.limits` and coordinates
// of magnitude above kMaxCoordinate (naming the frame and vertex). A glTF's external buffers
// are read only from inside the glTF's own folder.
MeshSequence load_animation(const std::string& input, const LoadOptions& options);

// Writes what animation_output_kind(output) says (core/io/output_kind.h): .pc2, .glb or a folder
// of OBJ frames; any other extension throws UsageError before anything is written.
void save_animation(const MeshSequence& seq, const std::string& output);

}   // namespace motex
