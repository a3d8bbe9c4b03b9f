// The terms of a played frame: a weighted sum of at most four source frames (issue 12),
//   positions[i] = sum over terms of weight * source_frame(frame)[i]
// One type for everyone who holds terms: the player fills them (core/runtime/frame_terms.h:
// terms_of, apply), the wire carries them byte for byte (proto/weights.h: encoding=weights),
// clients and the GLB writer read them.
#pragma once
#include <array>
#include <cstddef>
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

}   // namespace motex
