// glTF 2.0 morph-target animation (.gltf / .glb): the first mesh with morph targets and an
// animation of its node's weights, sampled at `fps`, with the node's world transform applied.
#pragma once
#include <string>

#include "core/mesh_sequence.h"

namespace motex {

MeshSequence read_gltf_morph(const std::string& path, float fps = 30.0f);

// Writes a GLB that plays the sequence: one mesh, one morph target per frame, and an
// animation that steps the weights (STEP interpolation) at seq.fps. Passes glTF-Validator.
void write_glb(const MeshSequence& seq, const std::string& path);
std::vector<uint8_t> glb_bytes(const MeshSequence& seq);

}  // namespace motex
