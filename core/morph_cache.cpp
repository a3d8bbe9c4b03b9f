#include "core/morph_cache.h"

#include <future>

#include "core/draco_codec.h"
#include "core/morph.h"

namespace motex {

size_t MorphFrames::bytes() const {
    size_t b = positions.size() * sizeof(float) + sizeof(*this);
    for (const auto& e : encoded) b += e.size();
    for (const auto& e : grid_keys) b += e.size();
    for (const auto& e : grid_deltas) b += e.size();
    return b;
}

struct MorphCache::Entry {
    std::shared_future<std::shared_ptr<const MorphFrames>> frames;
    size_t bytes = 0;
    uint64_t last_used = 0;
};

MorphCache::MorphCache(size_t max_bytes) : max_bytes_(max_bytes) {}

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
    if (texture.has_grid()) {
        // The chain from, synthesized..., landing on the texture's grid.
        const Grid& grid = texture.grid();
        const uint32_t V = src.vertex_count;
        std::vector<int32_t> prev(per), cur(per);
        grid.quantize(texture.frame(t.from), V, prev.data());
        for (uint32_t k = 0; k < t.steps; ++k) {
            const bool landing = k + 1 == t.steps;
            grid.quantize(landing ? texture.frame(t.landing) : m->positions.data() + k * per, V, cur.data());
            if (!landing) m->grid_keys.push_back(encode_grid_frame(cur.data(), V, settings.speed));
            m->grid_deltas.push_back(encode_grid_delta(prev.data(), cur.data(), V, settings.speed));
            prev.swap(cur);
        }
    }
    return m;
}

}  // namespace

std::shared_ptr<const MorphFrames> MorphCache::get(const MotionTexture& texture, const Transition& t) {
    std::string key = texture.version();
    key += ':' + std::to_string(t.from) + ':' + std::to_string(t.landing) + ':' + std::to_string(t.steps) + ':' +
           std::to_string(int(t.kind));
    std::promise<std::shared_ptr<const MorphFrames>> promise;
    std::shared_ptr<Entry> entry;
    {
        std::lock_guard lock(mutex_);
        auto it = map_.find(key);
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
    if (entry) return entry->frames.get();   // computed (or being computed) by another player

    std::shared_ptr<const MorphFrames> frames;
    try {
        frames = compute(texture, t);
    } catch (...) {
        std::lock_guard lock(mutex_);
        map_.erase(key);
        promise.set_exception(std::current_exception());
        throw;
    }
    promise.set_value(frames);
    std::lock_guard lock(mutex_);
    if (auto it = map_.find(key); it != map_.end()) {
        it->second->bytes = frames->bytes();
        bytes_ += it->second->bytes;
    }
    // Evict least recently used finished entries; players keep their own shared_ptr.
    while (bytes_ > max_bytes_ && map_.size() > 1) {
        auto victim = map_.end();
        for (auto it = map_.begin(); it != map_.end(); ++it)
            if (it->second->bytes > 0 && it->first != key &&
                (victim == map_.end() || it->second->last_used < victim->second->last_used))
                victim = it;
        if (victim == map_.end()) break;
        bytes_ -= victim->second->bytes;
        map_.erase(victim);
    }
    return frames;
}

size_t MorphCache::bytes() const {
    std::lock_guard lock(mutex_);
    return bytes_;
}

size_t MorphCache::entries() const {
    std::lock_guard lock(mutex_);
    return map_.size();
}

}  // namespace motex
