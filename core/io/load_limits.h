// Bounds on what loading an animation may allocate, checked before allocating: a 1 KB glTF
// can name a 1000 s animation, an accessor of 1e8 elements without data, or a key at 3e38 s.
// The CLI's defaults are generous; motexd passes its --max-upload-* flags for uploads.
#pragma once
#include <cstdint>
#include <string>

#include "core/format/surface.h"        // kMaxMaterialImageBytes
#include "core/format/value_limits.h"   // kMaxCoordinate

namespace motex {

struct LoadLimits {
    uint64_t max_frames = 20000;   // the build's cost matrix is frames^2 floats (1.6 GB)
    uint64_t max_vertices = 10000000;
    double max_seconds = 3600;                           // duration: frames / fps, or the last key time
    uint64_t max_output_bytes = uint64_t(16) << 30;      // positions and cost matrix: F x V x 12 + F^2 x 4
    uint64_t max_image_bytes = kMaxMaterialImageBytes;   // a glTF material's images, together
};

// Throws InputError(source, where, ...) when a sequence of this shape exceeds `limits`.
// Values are doubles so a caller can check a count before converting it to an integer.
void check_load_limits(const LoadLimits& limits, double frames, double vertices, double seconds,
                       const std::string& source, const std::string& where = "");

}   // namespace motex
