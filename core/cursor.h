// A cursor: everything needed to resume playback at one stream index exactly, on any process
// holding the same texture version. ~60 characters of base64url, checksummed.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

#include "core/transition.h"

namespace motex {

inline constexpr uint32_t kNoFrame = 0xFFFFFFFFu;

// The next item playback will emit at stream index `index`.
struct Cursor {
    uint64_t texture = 0;        // MotionTexture::version_id()
    uint64_t seed = 0;
    uint64_t index = 0;          // stream index of the next frame
    uint32_t frame = 0;          // next source frame (when step == 0)
    Transition transition;       // active transition (when step > 0)
    uint16_t step = 0;           // 0: next is source `frame`; k: next is synthesized frame k of `transition`
    uint8_t flags = 0;           // bit 0: next frame starts a transition (a cut's landing)
    uint32_t pending = kNoFrame; // on-demand transition target not yet started
    bool operator==(const Cursor&) const = default;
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
