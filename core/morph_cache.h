// Synthesized frames of transitions, computed once per (texture, transition) and shared by
// every player: positions and their Draco encodings (a cut has none, but its delta frame
// when the texture has a grid). Thread-safe; concurrent requests for the
// same transition compute it once. Bounded by bytes; least recently used entries go first.
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "core/motion_texture.h"

namespace motex {

struct MorphFrames {
    Transition transition;
    std::vector<float> positions;                 // (steps - 1) frames
    std::vector<std::vector<uint8_t>> encoded;    // Draco point clouds, one per synthesized frame
    // Delta frames, when the texture has a grid (core/grid_codec.h): a key per synthesized
    // frame, and the `steps` deltas from -> 1st synthesized -> ... -> landing.
    std::vector<std::vector<uint8_t>> grid_keys;
    std::vector<std::vector<uint8_t>> grid_deltas;
    size_t bytes() const;
};

class MorphCache {
public:
    explicit MorphCache(size_t max_bytes = size_t(256) << 20);
    std::shared_ptr<const MorphFrames> get(const MotionTexture& texture, const Transition& t);

    uint64_t hits() const { return hits_.load(); }
    uint64_t misses() const { return misses_.load(); }
    size_t bytes() const;
    size_t entries() const;

private:
    struct Entry;
    mutable std::mutex mutex_;
    std::unordered_map<std::string, std::shared_ptr<Entry>> map_;
    size_t max_bytes_, bytes_ = 0;
    uint64_t clock_ = 0;
    std::atomic<uint64_t> hits_{0}, misses_{0};
};

}  // namespace motex
