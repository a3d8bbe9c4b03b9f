// The world matrix of a glTF source's mesh node (section XFRM, issue 16): what the glTF loader
// applied to every sampled frame (core/io/gltf_morph.cpp), so a texture's positions are in the
// glTF scene's world space, and what takes them back to the mesh's local space for the Blender
// workflow (a base mesh + PC2 in local space on an object that carries the matrix: README
// "Blender"). 16 doubles, column-major (glTF's and glm's order): m[4 * column + row].
// A texture of a node without a transform (identity), or of an OBJ / PC2 source, has no XFRM:
// local space = world space.
#pragma once
#include <array>
#include <cstddef>
#include <span>
#include <string>

namespace motex {

using NodeMatrix = std::array<double, 16>;

inline constexpr NodeMatrix kIdentityMatrix = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

// "" when `m` (16 numbers) is a matrix a glTF node hierarchy can produce and motex can undo:
// every entry finite with |x| <= 1e15 (value_limits.h), affine (last row 0 0 0 1), and the
// linear part invertible and not nearly singular (its columns not nearly coplanar: |det| at
// least 1e-9 of the product of their lengths); otherwise what is wrong.
std::string node_matrix_problem(std::span<const double> m);

// The inverse of an affine matrix node_matrix_problem accepts.
NodeMatrix inverse_affine(const NodeMatrix& m);

// `m` applied to xyz triples in place (in double, rounded to float once per coordinate).
void transform_points(const NodeMatrix& m, std::span<float> xyz);

// A matrix from 16 numbers (the XFRM section, a MeshSequence's field); `m` must have 16.
NodeMatrix node_matrix(std::span<const double> m);

}   // namespace motex
