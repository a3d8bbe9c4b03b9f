// Endless playback of a Texture: deterministic per seed (same texture version and seed, same
// frames on any machine), resumable exactly from a cursor string. One Player per thread.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "motex/error.h"
#include "motex/export.h"
#include "motex/texture.h"

namespace motex::api {

inline constexpr uint32_t kSynthesized = 0xFFFFFFFFu;   // Frame::source_frame of a morph frame

// One source frame's share of a played frame: frame = sum of weight x source_frame(frame).
struct Term {
    uint32_t frame = 0;
    float weight = 0;
};

struct Frame {
    uint64_t index = 0;                     // position in the stream (0, 1, 2, ...)
    uint32_t source_frame = kSynthesized;   // the source frame shown, or kSynthesized
    bool transition_start = false;          // first frame of a transition
    bool on_demand = false;                 // part of a transition asked for with request_transition
    uint8_t term_count = 0;                 // 1 .. 4: distinct frames ascending, weights summing to 1
    Term terms[4];
};

class MOTEX_API Player {
public:
    // Starts at a source frame the seed picks.
    static Player from_seed(const Texture& texture, uint64_t seed);
    // Resumes exactly where `cursor` (from cursor(), `motex synth --print-cursor`) says.
    // Throws Error (BadCursor) for a forged cursor or one of another texture version.
    static Player from_cursor(const Texture& texture, const std::string& cursor);

    Player(Player&&) noexcept;
    Player& operator=(Player&&) noexcept;
    ~Player();

    // Writes the next frame's positions (vertices x 3 floats) to `xyz`, which holds `floats`
    // floats (Error BadArgument when fewer), and returns what the frame is.
    Frame next(float* xyz, size_t floats);
    // The cursor that resumes at the frame next() returns next (87 characters).
    std::string cursor() const;
    // Morphs to source frame `target` as soon as possible. Throws Error (BadArgument) when the
    // frame is out of range or not playable.
    void request_transition(uint32_t target);

    const Texture& texture() const;

private:
    struct Impl;
    explicit Player(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}   // namespace motex::api
