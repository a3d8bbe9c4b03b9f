// A cursor: everything needed to resume playback at one stream index exactly, on any process
// holding the same texture version. 87 characters of base64url, authenticated with a keyed MAC
// (HMAC-SHA256, truncated to 128 bits) so that only a process holding the key can make one.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/format/transition.h"

namespace motex {

inline constexpr uint32_t kNoFrame = 0xFFFFFFFFu;

inline constexpr uint8_t kCursorCutLanding = 1;   // next frame is a cut's landing (starts a transition)
inline constexpr uint8_t kCursorLanding = 2;      // next frame is the landing of `transition`
inline constexpr uint8_t kCursorOnDemand = 4;     // `transition` was asked for on demand

// The next item playback will emit at stream index `index`.
struct Cursor {
    uint64_t texture = 0;   // MotionTexture::version_id()
    uint64_t seed = 0;
    uint64_t index = 0;            // stream index of the next frame
    uint32_t frame = 0;            // next source frame (when step == 0)
    Transition transition;         // active transition (when step > 0)
    uint16_t step = 0;             // 0: next is source `frame`; k: next is synthesized frame k of `transition`
    uint8_t flags = 0;             // kCursor* bits below
    uint16_t run = 0;              // normal (frame to frame + 1) steps that led to `frame`, capped
    uint32_t pending = kNoFrame;   // on-demand transition target not yet started
    // Equal when they resume at the same state (a transition's cost and weight are not state).
    bool operator==(const Cursor& o) const {
        return texture == o.texture && seed == o.seed && index == o.index && frame == o.frame && step == o.step &&
            flags == o.flags && run == o.run && pending == o.pending && transition.same_path(o.transition);
    }
};

std::string encode_cursor(const Cursor& c);
// Throws CursorError when the text is not a cursor (bad base64, size, MAC, version).
// Does not check it against a texture: Player does that.
Cursor decode_cursor(std::string_view text);

// The process-wide MAC key of encode_cursor / decode_cursor. Until set, a fixed built-in key
// (what the `motex` CLI, which plays locally, uses): cursors a server makes with its own key
// are rejected by a process with another. Set it before any thread encodes cursors.
inline constexpr size_t kMinCursorKeyBytes = 16;
void set_cursor_key(std::string_view key);   // throws std::invalid_argument if too short
std::string default_cursor_key();            // the built-in key
std::string random_cursor_key();             // 32 bytes from the OS (getrandom)
// A key file's content without trailing whitespace (so `openssl rand -hex 32 > f` works).
// Throws std::runtime_error naming the file if it cannot be read or is shorter than the minimum.
std::string read_cursor_key_file(const std::string& path);

class CursorError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}   // namespace motex
