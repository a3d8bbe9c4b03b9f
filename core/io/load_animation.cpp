#include "core/io/load_animation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/format/error.h"
#include "core/io/gltf_morph.h"
#include "core/io/obj_sequence.h"
#include "core/io/output_kind.h"
#include "core/io/pc2.h"

namespace fs = std::filesystem;

namespace motex {

namespace {

MeshSequence read_any(const std::string& input, const LoadOptions& options) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) return read_obj_sequence(input, options.fps);
    if (!fs::exists(input, ec)) throw InputError(input, "", "no such file or folder");
    const std::string ext = lower_extension(input);
    if (ext == ".pc2") {
        if (options.topology.empty())
            throw InputError(input, "", "a PC2 file holds positions only: --topology OBJ is needed for its faces");
        return read_pc2(input, options.topology, options.fps);
    }
    if (ext == ".gltf" || ext == ".glb") return read_gltf_morph(input, options.fps, options.limits);
    if (ext == ".obj")
        throw InputError(input, "", "a single OBJ is one frame: pass the folder holding one .obj per frame");
    throw InputError(input, "", "unknown input type: expected a folder of .obj frames, a .pc2 or a .gltf/.glb");
}

// A coordinate near float's range builds "successfully" into a texture whose cost matrix is
// infinite; say which vertex instead.
void check_coordinates(const MeshSequence& seq, const std::string& input) {
    const size_t per = size_t(seq.vertex_count) * 3;
    for (size_t i = 0; i < seq.positions.size(); ++i)
        if (!(std::abs(double(seq.positions[i])) <= kMaxCoordinate)) {
            char value[32];
            std::snprintf(value, sizeof value, "%g", double(seq.positions[i]));
            throw InputError(input, "frame " + std::to_string(i / per) + ", vertex " + std::to_string(i % per / 3),
                             std::string("coordinate ") + value + " is beyond +-1e15");
        }
}

}   // namespace

MeshSequence load_animation(const std::string& input, const LoadOptions& options) {
    if (!(options.fps > 0) || !std::isfinite(options.fps)) throw UsageError("fps must be a positive number");
    MeshSequence seq = read_any(input, options);
    validate(seq, input);
    check_load_limits(options.limits, seq.frame_count, seq.vertex_count, seq.frame_count / double(options.fps), input);
    check_coordinates(seq, input);
    return seq;
}

void save_animation(const MeshSequence& seq, const std::string& output) {
    switch (animation_output_kind(output)) {
        case AnimationOutput::Pc2: return write_pc2(seq, output);
        case AnimationOutput::Glb: return write_glb(seq, output);
        case AnimationOutput::ObjFolder: return write_obj_sequence(seq, output);
    }
}

}   // namespace motex
