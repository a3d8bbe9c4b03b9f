// Quality figures of synthesized playback, each relative to the source (`motex analyze`), with
// the definitions an outside judge uses (lengths relative to the bounding-box diagonal d; a
// one-shot source's last -> first step is not a step, a loop's is, core/runtime/motion_stats.h):
//   accel ratio   max over output steps of the largest vertex second difference, over the source's
//   reversals     largest share, over steps, of the vertices moving more than 1e-4 d in both
//                 adjacent steps whose step vectors have cos < -0.5 (output and source)
//   coverage      share of source frames some output frame matches within RMS distance 1e-3 d
//   speed ratio   mean over steps of the mean vertex step length, output / source
//   synthesized   share of output frames that are not source frames
//   KS accel/speed  two-sample Kolmogorov-Smirnov statistic between the source's and the output's
//                 per-step max vertex second difference / per-step mean vertex step length
//   worst stretch the largest share of output source frames one stretch of frames/4 holds,
//                 over its share of the clip (an attractor: > 2)
//   period        smallest p that the second half of the output repeats at least twice, 0 if none
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/runtime/motion_texture.h"

namespace motex {

struct QualityReport {
    uint64_t seed = 0;
    uint64_t frames = 0;
    bool source_loop = false;   // the source plays as a loop (its wrap is a step)
    double source_max_accel = 0, output_max_accel = 0, accel_ratio = 0;
    double source_flips = 0, output_flips = 0;   // reversal shares (every vertex moving > 1e-4 d)
    double coverage = 0;
    uint32_t source_frames_used = 0;   // source frames matched within 1e-3 d
    double source_speed = 0, output_speed = 0, speed_ratio = 0;
    double synthesized_share = 0;
    double ks_accel = 0, ks_speed = 0;
    uint64_t period = 0;   // 0: no fixed period
    double worst_stretch =
        0;                // most, over stretches of frames/4, of (share of output source frames) / (share of frames)
    bool finite = true;   // no NaN or infinity in any output frame
    uint64_t transitions = 0;   // transitions taken
    uint64_t synthesized_frames = 0;
};

// `progress(done, frames)`, if set, is called every 256 played frames (the CLI's progress bar).
QualityReport analyze_playback(std::shared_ptr<const MotionTexture> texture, uint64_t seed, uint64_t frames,
                               const std::function<void(uint64_t, uint64_t)>& progress = {});
nlohmann::json to_json(const QualityReport& r);

// Playing the source frames in order on a loop, for comparison (what a naive loop scores).
QualityReport analyze_loop(const MotionTexture& texture, uint64_t frames);

// One line on how playback returns from the end of a one-shot clip, from a texture's metadata
// ("way back from the end: to frame 3 in 24 steps (spline), ..."), or "loop: the end wraps to
// frame 0"; empty for textures built before it was recorded.
std::string way_back_summary(const nlohmann::json& metadata);

// Two-sample Kolmogorov-Smirnov statistic: the largest gap between the empirical CDFs.
double ks_statistic(std::vector<double> a, std::vector<double> b);

}   // namespace motex
