// A Prometheus histogram with fixed upper bounds, safe to observe from any thread. observe() is
// a search over at most 16 bounds and two relaxed atomic adds: no lock, no allocation, so it
// can sit on every request and every live frame. Buckets are counted one by one and rendered
// cumulative; _count is their sum, so it always equals the +Inf bucket.
#pragma once
#include <array>
#include <atomic>
#include <cstdint>
#include <ostream>
#include <span>
#include <string_view>

namespace motex::server {

// Request durations, 0.5 ms to 60 s (a live stream's request lasts as long as the stream).
inline constexpr std::array<double, 16> kDurationBuckets = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1,
                                                            0.25,   0.5,   1,      2.5,   5,    10,    30,   60};
// Live-frame lateness, 1 ms to 1 s (a frame later than 1 s restarts the stream's schedule).
inline constexpr std::array<double, 11> kLatenessBuckets = {0.001, 0.002, 0.005, 0.01, 0.02, 0.033,
                                                            0.05,  0.1,   0.25,  0.5,  1};

class Histogram {
public:
    static constexpr size_t kMaxBounds = 16;
    explicit Histogram(std::span<const double> upper_bounds = kDurationBuckets);
    Histogram(const Histogram&) = delete;
    Histogram& operator=(const Histogram&) = delete;

    void observe(double seconds) noexcept;
    uint64_t count() const noexcept;

    // The _bucket, _sum and _count samples of `name`; `labels` are put before "le" (may be empty:
    // `method="GET",route="/healthz"`).
    void render(std::ostream& o, std::string_view name, std::string_view labels) const;

private:
    std::span<const double> bounds_;
    std::array<std::atomic<uint64_t>, kMaxBounds + 1> buckets_{};   // the last one: above every bound
    std::atomic<uint64_t> sum_ns_{0};
};

}   // namespace motex::server
