// What playback needs from a texture's build: how often to take a transition and the limits
// on-demand transitions are planned with. Stored in the .mtex metadata under "playback".
// A .mtex is untrusted input: MotionTexture::open rejects a "playback" block outside the
// builder's ranges (playback_error), and playback_params clamps to them whatever it reads.
#pragma once
#include <algorithm>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "core/runtime/morph.h"
#include "core/runtime/motion_texture.h"

namespace motex {

// The builder's range of transition lengths (morph_limits clamps --max-steps to it).
inline constexpr uint16_t kMaxTransitionSteps = 1000;

// The longest transition record a texture may hold: `max_steps`, except the way back from a
// one-shot's end (core/offline/transition_graph.cpp), which moves at the source's tempo and may take up
// to 4 x max_steps, bounded by 2 x the frame count and kMaxTransitionSteps.
inline uint16_t max_record_steps(uint16_t max_steps, uint32_t frame_count) {
    const uint32_t way_back = std::min<uint32_t>({kMaxTransitionSteps, 2 * frame_count, 4u * max_steps});
    return uint16_t(std::max<uint32_t>(max_steps, way_back));
}

struct PlaybackParams {
    TransitionMode mode = TransitionMode::Auto;
    MorphLimits limits;
    float leave_probability = 0.5f;
};

nlohmann::json to_json(const PlaybackParams& p);
// Never throws: missing or wrong-typed fields take their defaults, numbers are clamped to the
// builder's ranges (max_steps 1..1000, leave_probability 0..1, limits finite and >= 0).
PlaybackParams playback_params(const nlohmann::json& metadata);
inline PlaybackParams playback_params(const MotionTexture& t) { return playback_params(t.metadata()); }
// Why META's "playback" block is not one the builder could have written ("" when it is, or absent).
std::string playback_error(const nlohmann::json& metadata);

}   // namespace motex
