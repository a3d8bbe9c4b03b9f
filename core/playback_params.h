// What playback needs from a texture's build: how often to take a transition and the limits
// on-demand transitions are planned with. Stored in the .mtex metadata under "playback".
#pragma once
#include <nlohmann/json.hpp>

#include "core/morph.h"
#include "core/motion_texture.h"

namespace motex {

struct PlaybackParams {
    TransitionMode mode = TransitionMode::Auto;
    MorphLimits limits;
    float leave_probability = 0.5f;
};

nlohmann::json to_json(const PlaybackParams& p);
PlaybackParams playback_params(const nlohmann::json& metadata);
inline PlaybackParams playback_params(const MotionTexture& t) { return playback_params(t.metadata()); }

}  // namespace motex
