// A played frame as a weighted sum of at most four source frames (issue 12):
//   positions[i] = sum over terms of weight * source_frame(frame)[i]
// A source frame is one term (weight 1); a blend step two; a spline step up to four (its end
// tangents are differences of neighbouring source frames). The weights of every frame sum to 1,
// so a client may also write a frame as base + sum weight * (source - base) for any base frame
// (the GLB writer does: morph targets are displacements from one base frame).
//
// Terms are part of the determinism contract: the same texture version and seed give the same
// terms, bit for bit, and the player's positions are computed from exactly these float weights.
#pragma once
#include <array>
#include <cstdint>

namespace motex {

struct FrameTerm {
    uint32_t frame = 0;   // source frame
    float weight = 0;
    bool operator==(const FrameTerm&) const = default;
};

struct FrameTerms {
    static constexpr int kMax = 4;
    std::array<FrameTerm, kMax> term{};
    uint8_t count = 0;   // 1 .. kMax for a played frame; distinct frames, ascending

    static FrameTerms source(uint32_t frame) {
        FrameTerms t;
        t.term[0] = {frame, 1.0f};
        t.count = 1;
        return t;
    }
    const FrameTerm* begin() const { return term.data(); }
    const FrameTerm* end() const { return term.data() + count; }
    bool operator==(const FrameTerms& o) const {
        if (count != o.count) return false;
        for (int i = 0; i < count; ++i)
            if (!(term[size_t(i)] == o.term[size_t(i)])) return false;
        return true;
    }
};

}  // namespace motex
