#include "server/histogram.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace motex::server {

Histogram::Histogram(std::span<const double> upper_bounds) : bounds_(upper_bounds) {
    if (bounds_.size() > kMaxBounds) throw std::logic_error("Histogram: too many buckets");
}

void Histogram::observe(double seconds) noexcept {
    if (!(seconds >= 0)) seconds = 0;   // NaN or a clock step backwards
    size_t i = 0;
    while (i < bounds_.size() && seconds > bounds_[i]) ++i;
    buckets_[i].fetch_add(1, std::memory_order_relaxed);
    const double ns = std::min(seconds * 1e9, 1e18);
    sum_ns_.fetch_add(uint64_t(std::llround(ns)), std::memory_order_relaxed);
}

uint64_t Histogram::count() const noexcept {
    uint64_t n = 0;
    for (size_t i = 0; i <= bounds_.size(); ++i) n += buckets_[i].load(std::memory_order_relaxed);
    return n;
}

void Histogram::render(std::ostream& o, std::string_view name, std::string_view labels) const {
    const std::string_view sep = labels.empty() ? "" : ",";
    uint64_t cumulative = 0;
    char le[32];
    for (size_t i = 0; i <= bounds_.size(); ++i) {
        cumulative += buckets_[i].load(std::memory_order_relaxed);
        if (i < bounds_.size())
            std::snprintf(le, sizeof le, "%g", bounds_[i]);
        else
            std::snprintf(le, sizeof le, "+Inf");
        o << name << "_bucket{" << labels << sep << "le=\"" << le << "\"} " << cumulative << '\n';
    }
    char sum[32];
    std::snprintf(sum, sizeof sum, "%.9f", double(sum_ns_.load(std::memory_order_relaxed)) / 1e9);
    const std::string_view open = labels.empty() ? "" : "{", close = labels.empty() ? "" : "}";
    o << name << "_sum" << open << labels << close << ' ' << sum << '\n';
    o << name << "_count" << open << labels << close << ' ' << cumulative << '\n';
}

}   // namespace motex::server
