// PC2 point caches (Blender Mesh Cache modifier, 3ds Max): header "POINTCACHE2\0",
// int32 version 1, int32 points, float32 start frame, float32 sample rate, int32 samples,
// then samples x points x float32 xyz.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/offline/mesh_sequence.h"

namespace motex {

// Reads positions from `pc2_path` and faces from `topology_obj` (its vertex count must match).
MeshSequence read_pc2(const std::string& pc2_path, const std::string& topology_obj, float fps = 30.0f);
void write_pc2(const MeshSequence& seq, const std::string& path);
std::vector<uint8_t> pc2_bytes(const MeshSequence& seq);   // the same file, in memory

}   // namespace motex
