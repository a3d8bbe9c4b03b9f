#include "server/response_cache.h"

namespace motex::server {

namespace {
constexpr size_t kSeenKeys = 4096;   // recently seen keys kept for admission (~0.5 MB of keys)
}

ResponseCache::ResponseCache(size_t capacity_bytes) : capacity_(capacity_bytes) {}

std::shared_ptr<const CachedResponse> ResponseCache::get(const std::string& key) {
    if (!enabled()) return nullptr;
    std::lock_guard lock(mutex_);
    auto it = index_.find(key);
    if (it == index_.end()) {
        ++misses_;
        return nullptr;
    }
    ++hits_;
    lru_.splice(lru_.begin(), lru_, it->second);
    return it->second->second;
}

std::shared_ptr<void> ResponseCache::admit(const std::string& key, uint64_t body_bytes) {
    if (!enabled() || body_bytes > capacity_ / 64) return nullptr;
    std::lock_guard lock(mutex_);
    auto it = seen_index_.find(key);
    if (it != seen_index_.end()) {
        if (capturing_) return nullptr;   // stays seen: a later request may capture it
        seen_.erase(it->second);
        seen_index_.erase(it);
        capturing_ = true;
        return std::shared_ptr<void>(this, [](ResponseCache* c) {
            std::lock_guard l(c->mutex_);
            c->capturing_ = false;
        });
    }
    seen_.push_front(key);
    seen_index_[key] = seen_.begin();
    if (seen_.size() > kSeenKeys) {
        seen_index_.erase(seen_.back());
        seen_.pop_back();
    }
    return nullptr;
}

void ResponseCache::put(const std::string& key, std::shared_ptr<const CachedResponse> r) {
    if (!enabled() || !r) return;
    std::lock_guard lock(mutex_);
    if (index_.count(key)) return;   // another request filled it meanwhile
    bytes_ += r->body.size();
    lru_.emplace_front(key, std::move(r));
    index_[key] = lru_.begin();
    while (bytes_ > capacity_ && !lru_.empty()) {
        bytes_ -= lru_.back().second->body.size();
        index_.erase(lru_.back().first);
        lru_.pop_back();
    }
}

}   // namespace motex::server
