// A read-only view of source frames (frame-major xyz float32) shared by build-time and
// playback-time code: a MeshSequence and a MotionTexture both provide one.
#pragma once
#include <cstddef>
#include <cstdint>

namespace motex {

struct FrameView {
    const float* positions = nullptr;
    uint32_t frame_count = 0;
    uint32_t vertex_count = 0;
    const float* frame(uint32_t f) const { return positions + size_t(f) * vertex_count * 3; }
    size_t floats_per_frame() const { return size_t(vertex_count) * 3; }
};

}   // namespace motex
