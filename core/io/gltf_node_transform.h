// A glTF mesh node's world matrix: its own matrix or TRS composed with all its ancestors'
// (split out of gltf_morph.cpp). The glTF loader applies it to every sampled frame and keeps it
// in the sequence (MeshSequence::node_transform, section XFRM) for local-space exports.
#pragma once
#include <string>

#include "core/format/node_transform.h"

namespace motex_tinygltf {   // tinygltf as gltf_morph.cpp compiles it (its own namespace)
class Model;
}

namespace motex {

// Throws InputError naming `file` and the node for a bad child index, a node with two parents
// or a cycle; and for a world matrix node_matrix_problem refuses (singular, not finite).
NodeMatrix gltf_world_matrix(const motex_tinygltf::Model& model, int node, const std::string& file);

}   // namespace motex
