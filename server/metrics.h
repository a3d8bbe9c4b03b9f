// Process counters, rendered as Prometheus text at GET /metrics (README, "Metrics"). Every
// update on the request and frame paths is a relaxed atomic add: no lock, no allocation.
#pragma once
#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <string>

#include "server/histogram.h"
#include "server/worker_pool.h"

namespace motex::server {

// Index of a route in Metrics' table; kUnmatchedRoute: no route matched (404, or a request
// httplib rejected before routing).
using RouteId = size_t;
inline constexpr RouteId kUnmatchedRoute = 0;

struct Metrics {
    Metrics();

    std::atomic<int64_t> streams_active{0};
    std::atomic<uint64_t> frames_sent{0};
    std::atomic<uint64_t> sent_bytes{0};
    std::atomic<uint64_t> streams_total{0};
    std::atomic<uint64_t> bodies_recorded{0};       // frames bodies made in one recording pass
    std::atomic<uint64_t> bodies_played_twice{0};   // ... measured, then played again (long, or no room)
    Histogram frame_lateness{kLatenessBuckets};     // live streams: how late each frame was written
    std::atomic<uint64_t> streams_over_budget{0};   // live streams ended by --stream-send-budget
    std::atomic<int64_t> idle_connections{0};       // connections waiting in the idle parker
    WorkerCounters workers;                         // the HTTP worker pool's wake-ups

    // One pacer thread's streams (server/pacer.h): its own lateness histogram and stream count.
    struct Pacer {
        Histogram frame_lateness{kLatenessBuckets};
        std::atomic<int64_t> streams{0};
        std::atomic<int64_t> bodies{0};   // frames bodies it writes (server/pacer_body.h)
    };
    // Adds `n` pacers' series (pacer="0".."n-1"). Only before serving, like add_route.
    void add_pacers(size_t n);
    Pacer& pacer(size_t i) { return pacers_[i]; }
    size_t pacer_count() const { return pacers_.size(); }

    // Registers a route's labels (`method`, `route`: the pattern, e.g. /v1/textures/{id}/stream,
    // never the raw path, so the label set is bounded). Only before serving: the table is not
    // locked.
    RouteId add_route(std::string method, std::string pattern);
    // One answered request: its status code and how long it took, headers to last body byte.
    void observe_request(RouteId route, int status, double seconds) noexcept;

    std::string render_requests() const;   // motexd_requests_total, motexd_http_request_duration_seconds
    std::string render_pacers() const;     // motexd_pacer_frame_lateness_seconds, motexd_pacer_streams

private:
    static constexpr int kMinStatus = 100, kMaxStatus = 599;
    static constexpr size_t kStatusClasses = 5;   // 1xx..5xx
    struct Route {
        std::string method, pattern;
        std::array<Histogram, kStatusClasses> by_class;
    };
    std::deque<Route> routes_;   // a deque: entries never move, observe() holds no lock
    std::deque<Pacer> pacers_;
    std::array<std::atomic<uint64_t>, kMaxStatus - kMinStatus + 1> by_status_{};
};

// Values owned elsewhere, sampled at render time.
struct MetricsSnapshot {
    uint64_t sessions = 0;
    uint64_t textures = 0;
    uint64_t morph_hits = 0, morph_misses = 0, morph_bytes = 0, morph_entries = 0;
    uint64_t response_hits = 0, response_misses = 0, response_bytes = 0;
    std::map<std::string, uint64_t> jobs;              // state -> count
    std::map<std::string, uint64_t> library_reloads;   // trigger -> rescans (server/library.h)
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
