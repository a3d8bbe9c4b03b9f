// glTF 2.0 morph-target animation (.gltf / .glb): the first mesh with morph targets and an
// animation of its node's weights, sampled at `fps`, with the node's world transform applied.
// Writing GLB: core/io/gltf_weights_writer.h (included here for write_glb / glb_bytes).
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/io/gltf_weights_writer.h"
#include "core/io/load_limits.h"
#include "core/offline/mesh_sequence.h"

namespace motex {

// Samples at t = k / fps for every k with t <= the animation's last key time.
// Handles LINEAR / STEP / CUBICSPLINE weights, sparse and normalized or integer accessors,
// matrix or TRS node transforms with parents. Animations of node translation / rotation / scale
// are not applied (the static transform is). Rejects with InputError: non-triangle primitives,
// skinned meshes, required extensions other than KHR_mesh_quantization (e.g. Draco), malformed
// accessors, samplers or node hierarchies. The sequence is named after the file's stem.
// The primitive's TEXCOORD_0 and material (with its textures' images) are carried in the
// sequence's uv0 / material (core/io/gltf_surface.h says what is kept); TEXCOORD_0 of morph
// targets is not (UVs are static).
// External buffers (`uri`) are read only from the file's own folder (no absolute paths, no
// "..", no symlink out of it); data: URIs always. Sizes are checked against `limits` before
// the allocations they drive.
MeshSequence read_gltf_morph(const std::string& path, float fps = 30.0f, const LoadLimits& limits = {});
// Same over bytes in memory (a .gltf's JSON or a GLB, told apart by the GLB magic); `name` is
// used in errors and for the sequence name; external buffers are read only from inside
// `folder` ("" : none at all). The entry point for fuzzing.
MeshSequence read_gltf_morph_bytes(std::span<const uint8_t> bytes, const std::string& name, const std::string& folder,
                                   float fps = 30.0f, const LoadLimits& limits = {});
// Same, sampled at the given times (seconds); `fps` is stored in the result.
MeshSequence read_gltf_morph(const std::string& path, const std::vector<double>& times, float fps);

}   // namespace motex
