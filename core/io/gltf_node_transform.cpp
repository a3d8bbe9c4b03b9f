#include "core/io/gltf_node_transform.h"

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <vector>

#include "core/format/error.h"

// Declarations only: gltf_morph.cpp compiles the implementation under this same namespace.
#define tinygltf motex_tinygltf
#include <tiny_gltf.h>

namespace motex {

namespace {

std::string node_where(size_t i) { return "nodes[" + std::to_string(i) + "]"; }

glm::dmat4 local_transform(const tinygltf::Node& n) {
    if (n.matrix.size() == 16) return glm::make_mat4(n.matrix.data());   // both column-major
    glm::dmat4 m(1.0);
    if (n.translation.size() == 3) m = glm::translate(m, glm::make_vec3(n.translation.data()));
    if (n.rotation.size() == 4)
        m *= glm::mat4_cast(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
    if (n.scale.size() == 3) m = glm::scale(m, glm::make_vec3(n.scale.data()));
    return m;
}

}   // namespace

NodeMatrix gltf_world_matrix(const tinygltf::Model& m, int node, const std::string& file) {
    std::vector<int> parent(m.nodes.size(), -1);
    for (size_t i = 0; i < m.nodes.size(); ++i)
        for (int c : m.nodes[i].children) {
            if (c < 0 || size_t(c) >= m.nodes.size() || parent[size_t(c)] >= 0)
                throw InputError(file, node_where(i), "bad child " + std::to_string(c));
            parent[size_t(c)] = int(i);
        }
    glm::dmat4 world(1.0);
    size_t depth = 0;
    for (int n = node; n >= 0; n = parent[size_t(n)]) {
        if (++depth > m.nodes.size()) throw InputError(file, node_where(size_t(node)), "node hierarchy has a cycle");
        world = local_transform(m.nodes[size_t(n)]) * world;
    }
    NodeMatrix out;
    const double* p = glm::value_ptr(world);
    std::copy(p, p + 16, out.begin());
    // A glTF node matrix must be a TRS; a singular one would make the mesh's local space unreachable.
    if (const std::string e = node_matrix_problem(out); !e.empty())
        throw InputError(file, node_where(size_t(node)), "the mesh node's world matrix " + e);
    return out;
}

}   // namespace motex
