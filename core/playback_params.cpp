#include "core/playback_params.h"

namespace motex {

nlohmann::json to_json(const PlaybackParams& p) {
    return {{"mode", to_string(p.mode)},
            {"leave_probability", p.leave_probability},
            {"max_accel", p.limits.max_accel},
            {"max_flip_share", p.limits.max_flip_share},
            {"moving_speed", p.limits.moving_speed},
            {"max_steps", p.limits.max_steps}};
}

PlaybackParams playback_params(const nlohmann::json& metadata) {
    PlaybackParams p;
    auto it = metadata.find("playback");
    if (it == metadata.end() || !it->is_object()) return p;
    const auto& j = *it;
    std::string mode = j.value("mode", std::string("auto"));
    p.mode = mode == "spline" ? TransitionMode::Spline : mode == "blend" ? TransitionMode::Blend : TransitionMode::Auto;
    p.leave_probability = j.value("leave_probability", p.leave_probability);
    p.limits.max_accel = j.value("max_accel", 0.0f);
    p.limits.max_flip_share = j.value("max_flip_share", 0.0f);
    p.limits.moving_speed = j.value("moving_speed", 0.0f);
    p.limits.max_steps = j.value("max_steps", uint16_t(64));
    return p;
}

}  // namespace motex
