// Quality figures of synthesized playback, each relative to the source (`motex analyze`):
//   accel ratio  max over output steps of the largest vertex second difference, over the same for
//                the source's interior frames (playing a one-shot clip on a loop scores its jump)
//   flips        largest share of moving vertices reversing (cos < -0.5) in one step, output vs source
//   coverage     share of source frames shown at least once
//   period       smallest p that the second half of the output repeats at least twice, 0 if none
// Measures are those of core/motion_stats.h, the ones transition planning bounds.
#pragma once
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/motion_texture.h"

namespace motex {

struct QualityReport {
    uint64_t seed = 0;
    uint64_t frames = 0;
    double source_max_accel = 0, output_max_accel = 0, accel_ratio = 0;
    double source_flips = 0, output_flips = 0;
    double coverage = 0;
    uint32_t source_frames_used = 0;
    uint64_t period = 0;              // 0: no fixed period
    bool finite = true;               // no NaN or infinity in any output frame
    uint64_t transitions = 0;         // transitions taken
    uint64_t synthesized_frames = 0;
};

QualityReport analyze_playback(std::shared_ptr<const MotionTexture> texture, uint64_t seed, uint64_t frames);
nlohmann::json to_json(const QualityReport& r);

// Playing the source frames in order on a loop, for comparison (what a naive loop scores).
QualityReport analyze_loop(const MotionTexture& texture, uint64_t frames);

}  // namespace motex
