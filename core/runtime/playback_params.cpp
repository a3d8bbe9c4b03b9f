#include "core/runtime/playback_params.h"

#include <algorithm>
#include <cmath>

namespace motex {

nlohmann::json to_json(const PlaybackParams& p) {
    return {{"mode", to_string(p.mode)},
            {"leave_probability", p.leave_probability},
            {"max_accel", p.limits.max_accel},
            {"max_flip_share", p.limits.max_flip_share},
            {"moving_speed", p.limits.moving_speed},
            {"max_steps", p.limits.max_steps},
            {"speed_band", p.limits.speed_band},
            {"speed_floor", p.limits.speed_floor},
            {"typical_speed", p.limits.typical_speed}};
}

namespace {

// A finite number in [lo, hi], else `fallback` (absent / wrong type) or the nearest bound.
double number(const nlohmann::json& j, const char* key, double fallback, double lo, double hi) {
    auto it = j.find(key);
    if (it == j.end() || !it->is_number()) return fallback;
    const double v = it->get<double>();
    if (std::isnan(v)) return fallback;
    return std::clamp(v, lo, hi);
}

constexpr double kFloatMax = 3.4e38;

}   // namespace

PlaybackParams playback_params(const nlohmann::json& metadata) {
    PlaybackParams p;
    auto it = metadata.find("playback");
    if (it == metadata.end() || !it->is_object()) return p;
    const auto& j = *it;
    auto m = j.find("mode");
    const std::string mode = m != j.end() && m->is_string() ? m->get<std::string>() : "auto";
    p.mode = mode == "spline" ? TransitionMode::Spline : mode == "blend" ? TransitionMode::Blend : TransitionMode::Auto;
    p.leave_probability = float(number(j, "leave_probability", p.leave_probability, 0, 1));
    p.limits.max_accel = float(number(j, "max_accel", 0, 0, kFloatMax));
    p.limits.max_flip_share = float(number(j, "max_flip_share", 0, 0, kFloatMax));
    p.limits.moving_speed = float(number(j, "moving_speed", 0, 0, kFloatMax));
    p.limits.max_steps = uint16_t(number(j, "max_steps", 64, 1, kMaxTransitionSteps));
    // Tempo limits (absent in older textures: 0 turns the check off, as it was for them).
    p.limits.speed_band = float(number(j, "speed_band", 0, 0, 100));
    p.limits.speed_floor = float(number(j, "speed_floor", 0, 0, kFloatMax));
    p.limits.typical_speed = float(number(j, "typical_speed", 0, 0, kFloatMax));
    return p;
}

std::string playback_error(const nlohmann::json& metadata) {
    auto it = metadata.find("playback");
    if (it == metadata.end()) return "";
    if (!it->is_object()) return "\"playback\" must be an object";
    const auto& j = *it;
    if (auto m = j.find("mode"); m != j.end() && (!m->is_string() || (*m != "auto" && *m != "spline" && *m != "blend")))
        return "\"playback.mode\" must be \"auto\", \"spline\" or \"blend\"";
    const auto check = [&](const char* key, double lo, double hi, bool integer) -> std::string {
        auto v = j.find(key);
        if (v == j.end()) return "";
        const bool ok = v->is_number() && std::isfinite(v->get<double>()) && v->get<double>() >= lo &&
            v->get<double>() <= hi && (!integer || v->is_number_integer());
        if (ok) return "";
        return "\"playback." + std::string(key) + "\" must be " + (integer ? "an integer" : "a number") + " in [" +
            nlohmann::json(lo).dump() + ", " + nlohmann::json(hi).dump() + "], not " + v->dump();
    };
    for (const std::string& e :
         {check("max_steps", 1, kMaxTransitionSteps, true), check("leave_probability", 0, 1, false),
          check("max_accel", 0, kFloatMax, false), check("max_flip_share", 0, kFloatMax, false),
          check("moving_speed", 0, kFloatMax, false), check("speed_band", 0, 100, false),
          check("speed_floor", 0, kFloatMax, false), check("typical_speed", 0, kFloatMax, false)})
        if (!e.empty()) return e;
    return "";
}

}   // namespace motex
