// Synthesized frames of transitions, computed once per (texture, transition) and shared by
// every player: positions and their Draco encodings, and on demand the delta frames (a cut has
// no synthesized frame, but a delta frame when the texture has a grid). Thread-safe; concurrent requests for the
// same transition compute it once. Bounded by bytes; least recently used entries go first.
// What a texture or cursor can make it do is bounded: room is made (evicting) before a
// computation starts, an entry larger than the whole cache is refused (MorphTooLarge), and at
// most `max_computing` transitions are computed at once; a request that waits longer than
// `wait_seconds` for a turn fails with MorphBusy (a server answers 503 + Retry-After).
#pragma once
#include <atomic>
#include <condition_variable>
#include <stdexcept>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/runtime/motion_texture.h"

namespace motex {

// Delta frames of a transition (core/format/grid_codec.h): a key per synthesized frame, and the
// `steps` deltas from -> 1st synthesized -> ... -> landing.
struct MorphGridFrames {
    std::vector<std::vector<uint8_t>> keys;
    std::vector<std::vector<uint8_t>> deltas;
    size_t bytes() const;
};

struct MorphFrames {
    Transition transition;
    std::vector<float> positions;                // (steps - 1) frames
    std::vector<std::vector<uint8_t>> encoded;   // Draco point clouds, one per synthesized frame
    size_t bytes() const;                        // without the grid frames

    // The delta frames, or null until a player that sends them asked for this transition
    // (MorphCache::get with grid = true): streams in the default encoding never pay for them.
    const MorphGridFrames* grid() const { return grid_ready_.load(std::memory_order_acquire) ? &grid_ : nullptr; }

private:
    friend class MorphCache;
    mutable std::once_flag grid_once_;
    mutable MorphGridFrames grid_;
    mutable std::atomic<bool> grid_ready_{false};
};

// A transition whose frames would not fit in the cache at all.
class MorphTooLarge : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};
// No computation slot (or room) became free in time: transient, retry later.
class MorphBusy : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class MorphCache {
public:
    explicit MorphCache(size_t max_bytes = size_t(256) << 20, size_t max_computing = 4, double wait_seconds = 10);
    // Upper bound of the bytes `t`'s entry takes in a cache (positions, Draco frames, grid frames).
    static size_t estimate_bytes(const MotionTexture& texture, const Transition& t, bool grid);
    // `grid`: also the delta frames (textures with a grid), computed once, on first request.
    std::shared_ptr<const MorphFrames> get(const MotionTexture& texture, const Transition& t, bool grid = false);

    uint64_t hits() const { return hits_.load(); }
    uint64_t misses() const { return misses_.load(); }
    size_t bytes() const;
    size_t entries() const;
    size_t peak_computing() const;   // most transitions ever computed at once (<= max_computing)

private:
    void ensure_grid(const MotionTexture& texture, const MorphFrames& frames, const std::string& key);
    // Waits for a computation slot and `bytes` of room (evicting finished entries); throws.
    void admit(std::unique_lock<std::mutex>& lock, size_t bytes, const std::string& key);
    void release(size_t bytes);
    void evict_locked(size_t need, const std::string& keep);
    struct Entry;
    mutable std::mutex mutex_;
    std::condition_variable turn_;
    std::unordered_map<std::string, std::shared_ptr<Entry>> map_;
    size_t max_bytes_, bytes_ = 0;
    size_t max_computing_, computing_ = 0, reserved_ = 0, peak_ = 0;   // in-flight computations and their estimates
    double wait_seconds_;
    uint64_t clock_ = 0;
    std::atomic<uint64_t> hits_{0}, misses_{0};
};

}   // namespace motex
