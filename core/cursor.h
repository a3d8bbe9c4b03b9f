// A cursor: everything needed to resume playback at one stream index exactly, on any process
// holding the same texture version. ~60 characters of base64url, checksummed.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/transition.h"

namespace motex {

inline constexpr uint32_t kNoFrame = 0xFFFFFFFFu;

inline constexpr uint8_t kCursorCutLanding = 1;   // next frame is a cut's landing (starts a transition)
inline constexpr uint8_t kCursorLanding = 2;      // next frame is the landing of `transition`
inline constexpr uint8_t kCursorOnDemand = 4;     // `transition` was asked for on demand

// The next item playback will emit at stream index `index`.
struct Cursor {
    uint64_t texture = 0;        // MotionTexture::version_id()
    uint64_t seed = 0;
    uint64_t index = 0;          // stream index of the next frame
    uint32_t frame = 0;          // next source frame (when step == 0)
    Transition transition;       // active transition (when step > 0)
    uint16_t step = 0;           // 0: next is source `frame`; k: next is synthesized frame k of `transition`
    uint8_t flags = 0;           // kCursor* bits below
    uint16_t run = 0;            // normal (frame to frame + 1) steps that led to `frame`, capped
    uint32_t pending = kNoFrame; // on-demand transition target not yet started
    // Equal when they resume at the same state (a transition's cost and weight are not state).
    bool operator==(const Cursor& o) const {
        return texture == o.texture && seed == o.seed && index == o.index && frame == o.frame &&
               step == o.step && flags == o.flags && run == o.run && pending == o.pending &&
               transition.same_path(o.transition);
    }
};

std::string encode_cursor(const Cursor& c);
// Throws CursorError when the text is not a cursor (bad base64, size, checksum, version).
// Does not check it against a texture: Player does that.
Cursor decode_cursor(std::string_view text);

class CursorError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace motex
