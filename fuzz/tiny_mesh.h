// A tiny deterministic animation (a 4 x 3 vertex sheet waving through two periods) for the
// fuzz targets' seed inputs and test textures: small inputs keep every execution fast.
#pragma once
#include <cmath>
#include <cstdint>

#include "core/offline/mesh_sequence.h"

namespace motex::fuzz {

inline MeshSequence tiny_sequence(uint32_t frames = 24) {
    constexpr uint32_t kCols = 4, kRows = 3;
    MeshSequence s;
    s.name = "tiny";
    s.vertex_count = kCols * kRows;
    s.frame_count = frames;
    for (uint32_t r = 0; r + 1 < kRows; ++r)
        for (uint32_t c = 0; c + 1 < kCols; ++c) {
            const uint32_t a = r * kCols + c, b = a + 1, d = a + kCols, e = d + 1;
            s.triangles.insert(s.triangles.end(), {a, b, e, a, e, d});
        }
    for (uint32_t f = 0; f < frames; ++f) {
        const double phase = 2 * 3.14159265358979 * 2 * f / frames;   // two periods: repeats
        for (uint32_t r = 0; r < kRows; ++r)
            for (uint32_t c = 0; c < kCols; ++c)
                s.positions.insert(s.positions.end(),
                                   {float(c) * 0.3f, float(r) * 0.3f, float(0.1 * c * std::sin(phase + 0.7 * c))});
    }
    return s;
}

}   // namespace motex::fuzz
