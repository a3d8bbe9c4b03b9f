// A bounded LRU of whole frames?n=N response bodies, so a repeated identical request is one write
// of bytes already made instead of two player passes (measure, then write) and a copy per batch.
//
// Responses are deterministic: the same texture version, start cursor and stream description
// give the same bytes (ARCHITECTURE.md, "Determinism per seed"). The key is the start cursor
// (texture version id, seed, position) plus the HELLO JSON, which names the full texture version
// and everything a client needs to decode the stream (count, fps, any encoding), so a replaced
// texture (new version) or a different parameter never hits an old entry; old versions age out.
//
// Admission on the second request of a key: a first request only leaves its key in a small
// list of recently seen keys, so a stream of distinct requests (different seeds) costs no extra
// copy. Capturing a body costs a copy of it (and page faults for a fresh buffer): one capture at
// a time, so a workload that churns the cache (more distinct repeated bodies than fit) pays for
// at most one, and bodies over 1/64 of the capacity (1 MiB of the default 64 MiB) are never
// cached: pdance's 7.4 MB bodies measured 3-6x slower when every second request captured one.
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace motex::server {

struct CachedResponse {
    std::vector<uint8_t> body;
    std::string end_cursor;    // X-Motex-Cursor
    uint64_t next_index = 0;   // X-Motex-Next-Index
    uint64_t frames = 0;       // FRAME messages in body (metrics)
};

class ResponseCache {
public:
    explicit ResponseCache(size_t capacity_bytes);   // 0: disabled

    bool enabled() const { return capacity_ > 0; }
    std::shared_ptr<const CachedResponse> get(const std::string& key);
    // After a miss: non-null if this key was seen recently and no other capture is running, so
    // the response should be captured and put() here; the capture ends when the token is
    // destroyed. Records the key otherwise.
    std::shared_ptr<void> admit(const std::string& key, uint64_t body_bytes);
    void put(const std::string& key, std::shared_ptr<const CachedResponse> r);

    // Counters for /metrics: written under the lock, read without it.
    uint64_t hits() const { return hits_.load(std::memory_order_relaxed); }
    uint64_t misses() const { return misses_.load(std::memory_order_relaxed); }
    size_t bytes() const { return bytes_.load(std::memory_order_relaxed); }

private:
    using Lru = std::list<std::pair<std::string, std::shared_ptr<const CachedResponse>>>;
    const size_t capacity_;
    mutable std::mutex mutex_;
    Lru lru_;   // front: most recent
    std::unordered_map<std::string, Lru::iterator> index_;
    std::list<std::string> seen_;   // keys requested once, most recent first (bounded)
    std::unordered_map<std::string, std::list<std::string>::iterator> seen_index_;
    std::atomic<size_t> bytes_{0};
    bool capturing_ = false;
    std::atomic<uint64_t> hits_{0}, misses_{0};
};

}   // namespace motex::server
