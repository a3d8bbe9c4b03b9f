// Process counters, rendered as Prometheus text at GET /metrics.
#pragma once
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace motex::server {

struct Metrics {
    std::atomic<int64_t> streams_active{0};
    std::atomic<uint64_t> frames_sent{0};
    std::atomic<uint64_t> bytes_sent{0};
    std::atomic<uint64_t> streams_total{0};

    void count_request(int status);
    std::map<int, uint64_t> requests() const;

private:
    mutable std::mutex mutex_;
    std::map<int, uint64_t> requests_;
};

// Values owned elsewhere, sampled at render time.
struct MetricsSnapshot {
    uint64_t sessions = 0;
    uint64_t textures = 0;
    uint64_t morph_hits = 0, morph_misses = 0, morph_bytes = 0, morph_entries = 0;
    uint64_t response_hits = 0, response_misses = 0, response_bytes = 0;
    std::map<std::string, uint64_t> jobs;   // state -> count
};

std::string render_prometheus(const Metrics& m, const MetricsSnapshot& s);

// One stream slot: streams_active counts the slots held. Both ends of the counter are here:
// try_acquire() takes one (or none, over `limit`), the destructor gives it back.
class StreamSlot {
public:
    static std::shared_ptr<StreamSlot> try_acquire(Metrics& m, size_t limit) {
        if (size_t(++m.streams_active) > limit) {
            --m.streams_active;
            return nullptr;
        }
        return std::shared_ptr<StreamSlot>(new StreamSlot(m));
    }
    ~StreamSlot() { --m_.streams_active; }
    StreamSlot(const StreamSlot&) = delete;
    StreamSlot& operator=(const StreamSlot&) = delete;

private:
    explicit StreamSlot(Metrics& m) : m_(m) { ++m_.streams_total; }
    Metrics& m_;
};

}   // namespace motex::server
