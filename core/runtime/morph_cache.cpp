#include "core/runtime/morph_cache.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <future>

#include "core/format/grid_codec.h"

#include "core/format/draco_codec.h"
#include "core/runtime/morph.h"

namespace motex {

size_t MorphFrames::bytes() const {
    size_t b = positions.size() * sizeof(float) + sizeof(*this);
    for (const auto& e : encoded) b += e.size();
    return b;
}

size_t MorphGridFrames::bytes() const {
    size_t b = 0;
    for (const auto& e : keys) b += e.size();
    for (const auto& e : deltas) b += e.size();
    return b;
}

struct MorphCache::Entry {
    std::shared_future<std::shared_ptr<const MorphFrames>> frames;
    size_t bytes = 0;   // once computed (0 while computing)
    uint64_t last_used = 0;
};

MorphCache::MorphCache(size_t max_bytes, size_t max_computing, double wait_seconds)
    : max_bytes_(max_bytes), max_computing_(std::max<size_t>(max_computing, 1)), wait_seconds_(wait_seconds) {}

size_t MorphCache::estimate_bytes(const MotionTexture& texture, const Transition& t, bool grid) {
    // A Draco frame (quantized, or lossless floats / int32) is at most the raw 12 bytes a
    // vertex plus its header; positions are exact. In 128 bits: steps and vertices are untrusted.
    using u128 = unsigned __int128;
    const u128 frame = u128(texture.vertex_count()) * 12, draco = frame + 1024;
    const u128 mid = t.steps > 0 ? t.steps - 1u : 0;
    u128 b = sizeof(MorphFrames) + mid * (frame + draco);
    if (grid && texture.has_grid()) b += mid * draco + u128(t.steps) * draco;
    return b > u128(SIZE_MAX) ? SIZE_MAX : size_t(b);
}

namespace {

DracoSettings draco_settings(const MotionTexture& texture) {
    DracoSettings s;
    const auto& meta = texture.metadata();
    if (auto it = meta.find("draco"); it != meta.end() && it->is_object()) {
        s.quantization_bits = it->value("quantization_bits", s.quantization_bits);
        s.speed = it->value("speed", s.speed);
    }
    return s;
}

std::shared_ptr<const MorphFrames> compute(const MotionTexture& texture, const Transition& t) {
    FrameView src{texture.positions().data(), texture.frame_count(), texture.vertex_count()};
    auto m = std::make_shared<MorphFrames>();
    m->transition = t;
    if (t.steps > 1) m->positions = synthesize(src, t);
    const DracoSettings settings = draco_settings(texture);
    const size_t per = src.floats_per_frame();
    for (uint32_t k = 0; k + 1 < t.steps; ++k)
        m->encoded.push_back(encode_frame(m->positions.data() + k * per, src.vertex_count, settings));
    return m;
}

// The chain from, synthesized..., landing on the texture's grid: keys and deltas.
MorphGridFrames compute_grid(const MotionTexture& texture, const MorphFrames& m) {
    MorphGridFrames g;
    const Transition& t = m.transition;
    const Grid& grid = texture.grid();
    const uint32_t V = texture.vertex_count();
    const size_t per = size_t(V) * 3;
    const int speed = draco_settings(texture).speed;
    std::vector<int32_t> prev(per), cur(per);
    grid.quantize(texture.frame(t.from), V, prev.data());
    for (uint32_t k = 0; k < t.steps; ++k) {
        const bool landing = k + 1 == t.steps;
        grid.quantize(landing ? texture.frame(t.landing) : m.positions.data() + k * per, V, cur.data());
        if (!landing) g.keys.push_back(encode_grid_frame(cur.data(), V, speed));
        g.deltas.push_back(encode_grid_delta(prev.data(), cur.data(), V, speed));
        prev.swap(cur);
    }
    return g;
}

}   // namespace

void MorphCache::evict_locked(size_t need, const std::string& keep) {
    // Least recently used finished entries first; players keep their own shared_ptr.
    while (bytes_ + reserved_ + need > max_bytes_) {
        auto victim = map_.end();
        for (auto it = map_.begin(); it != map_.end(); ++it)
            if (it->second->bytes > 0 && it->first != keep &&
                (victim == map_.end() || it->second->last_used < victim->second->last_used))
                victim = it;
        if (victim == map_.end()) return;
        bytes_ -= victim->second->bytes;
        map_.erase(victim);
    }
}

void MorphCache::admit(std::unique_lock<std::mutex>& lock, size_t bytes, const std::string& key) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_seconds_);
    for (;;) {
        if (computing_ < max_computing_) {
            evict_locked(bytes, key);
            if (bytes_ + reserved_ + bytes <= max_bytes_ || reserved_ == 0) break;   // else: in-flight work frees room
        }
        if (turn_.wait_until(lock, deadline) == std::cv_status::timeout)
            throw MorphBusy("morph cache: " + std::to_string(computing_) +
                            " transitions are being computed; try again");
    }
    ++computing_;
    peak_ = std::max(peak_, computing_);
    reserved_ += bytes;
}

void MorphCache::release(size_t bytes) {
    --computing_;
    reserved_ -= bytes;
    turn_.notify_all();
}

void MorphCache::ensure_grid(const MotionTexture& texture, const MorphFrames& frames, const std::string& key) {
    if (!texture.has_grid() || frames.grid()) return;
    std::call_once(frames.grid_once_, [&] {
        const size_t need =
            estimate_bytes(texture, frames.transition, true) - estimate_bytes(texture, frames.transition, false);
        {
            std::unique_lock lock(mutex_);
            admit(lock, need, key);   // throws: call_once lets a later request retry
        }
        try {
            frames.grid_ = compute_grid(texture, frames);
        } catch (...) {
            std::lock_guard lock(mutex_);
            release(need);
            throw;
        }
        // Published and accounted under the cache's lock, so that get()'s own accounting of a
        // fresh entry sees either both or neither.
        std::lock_guard lock(mutex_);
        release(need);
        frames.grid_ready_.store(true, std::memory_order_release);
        if (auto it = map_.find(key); it != map_.end() && it->second->bytes > 0) {
            it->second->bytes += frames.grid_.bytes();
            bytes_ += frames.grid_.bytes();
            evict_locked(0, key);
        }
    });
}

std::shared_ptr<const MorphFrames> MorphCache::get(const MotionTexture& texture, const Transition& t, bool grid) {
    std::string key = texture.version();
    key += ':' + std::to_string(t.from) + ':' + std::to_string(t.landing) + ':' + std::to_string(t.steps) + ':' +
        std::to_string(int(t.kind));
    std::promise<std::shared_ptr<const MorphFrames>> promise;
    std::shared_ptr<Entry> entry;
    const size_t need = estimate_bytes(texture, t, false);
    {
        std::unique_lock lock(mutex_);
        auto it = map_.find(key);
        if (it == map_.end()) {
            const size_t whole = estimate_bytes(texture, t, grid);
            if (whole > max_bytes_)
                throw MorphTooLarge("transition " + std::to_string(t.from) + " -> " + std::to_string(t.landing) + " (" +
                                    std::to_string(t.steps) + " steps) needs up to " + std::to_string(whole) +
                                    " bytes, more than the morph cache's " + std::to_string(max_bytes_));
            admit(lock, need, key);
            it = map_.find(key);   // another request may have started it while we waited
            if (it != map_.end()) release(need);
        }
        if (it != map_.end()) {
            it->second->last_used = ++clock_;
            ++hits_;
            entry = it->second;
        } else {
            ++misses_;
            entry = std::make_shared<Entry>();
            entry->frames = promise.get_future().share();
            entry->last_used = ++clock_;
            map_.emplace(key, entry);
            entry.reset();   // we compute it below
        }
    }
    if (entry) {
        auto frames = entry->frames.get();   // computed (or being computed) by another player
        if (grid) ensure_grid(texture, *frames, key);
        return frames;
    }

    std::shared_ptr<const MorphFrames> frames;
    try {
        frames = compute(texture, t);
    } catch (...) {
        std::lock_guard lock(mutex_);
        map_.erase(key);
        release(need);
        promise.set_exception(std::current_exception());
        throw;
    }
    promise.set_value(frames);
    {
        std::lock_guard lock(mutex_);
        release(need);
        if (auto it = map_.find(key); it != map_.end()) {
            it->second->bytes = frames->bytes() + (frames->grid() ? frames->grid()->bytes() : 0);
            bytes_ += it->second->bytes;
        }
        evict_locked(0, key);
    }
    if (grid) ensure_grid(texture, *frames, key);
    return frames;
}

size_t MorphCache::bytes() const {
    std::lock_guard lock(mutex_);
    return bytes_;
}

size_t MorphCache::peak_computing() const {
    std::lock_guard lock(mutex_);
    return peak_;
}

size_t MorphCache::entries() const {
    std::lock_guard lock(mutex_);
    return map_.size();
}

}   // namespace motex
