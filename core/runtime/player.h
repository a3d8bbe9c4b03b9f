// Playback: an endless, seamless, random walk through a motion texture, deterministic per
// seed. Constant work per frame (synthesized frames come from the MorphCache).
#pragma once
#include <cstdint>
#include <memory>
#include <span>

#include "core/runtime/cursor.h"
#include "core/runtime/frame_terms.h"
#include "core/runtime/morph_cache.h"
#include "core/runtime/motion_texture.h"
#include "core/runtime/playback_params.h"

namespace motex {

struct PlayedFrame {
    uint64_t index = 0;                 // stream index
    uint32_t source_frame = kNoFrame;   // source frame, or kNoFrame for a synthesized frame
    bool transition_start = false;      // first frame of a transition (synthesized or a cut's landing)
    bool on_demand = false;             // part of a transition asked for with request_transition
    Transition transition;              // the transition this frame belongs to, if any
    uint16_t step = 0;                  // 1 .. steps-1 for synthesized frames
    const float* positions = nullptr;   // vertex_count xyz; valid until the next call to next()
    // positions as a weighted sum of source frames (core/runtime/frame_terms.h): {(source_frame, 1)}, or
    // terms_of(frame_count, transition, step) for a synthesized frame; positions are computed
    // from exactly these float weights. Part of the determinism contract.
    FrameTerms terms;
    std::span<const uint8_t> encoded;   // Draco point cloud; valid until the next call to next()
    // Delta frames (with set_delta_frames(true), else empty): this frame as a key, and the
    // difference from the frame this player returned before it (empty for the first frame).
    std::span<const uint8_t> grid_key;
    std::span<const uint8_t> grid_delta;
};

class Player {
public:
    // Starts at a source frame chosen by the seed.
    Player(std::shared_ptr<const MotionTexture> texture, std::shared_ptr<MorphCache> cache, uint64_t seed);
    // Resumes exactly where `cursor` says. Throws CursorError if the cursor is for another texture
    // version or does not describe a valid state of this texture.
    Player(std::shared_ptr<const MotionTexture> texture, std::shared_ptr<MorphCache> cache, const Cursor& cursor);

    const PlayedFrame& next();
    Cursor cursor() const { return state_; }   // resumes at the frame next() returns next
    // Morphs to source frame `target` as soon as possible (after the current source frame).
    // Throws UsageError if target is out of range or not playable.
    void request_transition(uint32_t target);

    const MotionTexture& texture() const { return *texture_; }
    // What the last frame's spans (encoded, grid_key, grid_delta) point into when not the
    // texture: the transition's cached frames, or null. A holder of it keeps those spans valid
    // past the next call to next() (server/recorded_body.h).
    const std::shared_ptr<const MorphFrames>& frame_owner() const { return owner_; }
    // Fill PlayedFrame's grid_key / grid_delta (textures with a grid; off by default, so that the
    // MorphCache computes delta frames only for transitions a delta stream plays).
    void set_delta_frames(bool on) { delta_frames_ = on && texture_->has_grid(); }
    // Terms only (encoding=weights): synthesized frames get their terms but no positions,
    // Draco or delta buffers, so the MorphCache never computes a transition for this player.
    // Source frames keep their (mmapped, free) data. Turning it off also turns delta frames off.
    void set_frame_data(bool on) {
        frame_data_ = on;
        if (!on) delta_frames_ = false;
    }

private:
    void decide_after(uint32_t frame);
    // The active transition's cached frames, with its delta frames when `grid`.
    const MorphFrames& morph(const Transition& t, bool grid);
    std::shared_ptr<const MotionTexture> texture_;
    std::shared_ptr<MorphCache> cache_;
    std::shared_ptr<const MorphFrames> morph_;   // frames of the active transition
    std::shared_ptr<const MorphFrames> owner_;   // what out_'s spans point into (frame_owner())
    PlaybackParams params_;
    Cursor state_;
    PlayedFrame out_;
    bool first_ = true;   // no frame returned yet: no delta for the next one
    bool delta_frames_ = false;
    bool frame_data_ = true;
};

// Plans an on-demand transition the way Player does (for tests and the daemon).
Transition plan_on_demand(const MotionTexture& texture, uint32_t from, uint32_t target);

}   // namespace motex
