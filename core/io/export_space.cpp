#include "core/io/export_space.h"

#include <cmath>

#include "core/format/error.h"
#include "core/format/node_transform.h"

namespace motex {

ExportSpace parse_export_space(const std::string& name) {
    if (name == "local") return ExportSpace::Local;
    if (name == "world") return ExportSpace::World;
    throw UsageError("unknown space '" + name + "' (local or world)");
}

const char* to_string(ExportSpace space) { return space == ExportSpace::Local ? "local" : "world"; }

bool transforms_positions(const MotionTexture& texture, ExportSpace space) {
    return space == ExportSpace::Local && !texture.node_transform().empty();
}

void to_export_space(const MotionTexture& texture, ExportSpace space, std::span<float> xyz) {
    if (!transforms_positions(texture, space)) return;
    transform_points(inverse_affine(node_matrix(texture.node_transform())), xyz);
    // XFRM is validated, but a tiny scale's inverse can still take a large coordinate past float.
    for (size_t i = 0; i < xyz.size(); ++i)
        if (!std::isfinite(xyz[i]))
            throw UsageError(texture.name() + ": vertex " + std::to_string(i / 3) +
                             " has no finite float coordinate in the mesh's local space (use --space world)");
}

}   // namespace motex
