#include "server/metrics.h"

#include <sstream>

#include "server/connection_count.h"
#include "server/process_metrics.h"

namespace motex::server {

Metrics::Metrics() { add_route("any", "unmatched"); }

RouteId Metrics::add_route(std::string method, std::string pattern) {
    for (RouteId i = 0; i < routes_.size(); ++i)
        if (routes_[i].method == method && routes_[i].pattern == pattern) return i;
    routes_.emplace_back();
    routes_.back().method = std::move(method);
    routes_.back().pattern = std::move(pattern);
    return routes_.size() - 1;
}

void Metrics::observe_request(RouteId route, int status, double seconds) noexcept {
    if (status >= kMinStatus && status <= kMaxStatus)
        by_status_[size_t(status - kMinStatus)].fetch_add(1, std::memory_order_relaxed);
    const size_t cls = status >= 100 && status < 600 ? size_t(status / 100 - 1) : kStatusClasses - 1;
    if (route >= routes_.size()) route = kUnmatchedRoute;
    routes_[route].by_class[cls].observe(seconds);
}

void Metrics::add_pacers(size_t n) {
    for (size_t i = 0; i < n; ++i) pacers_.emplace_back();
}

std::string Metrics::render_pacers() const {
    std::ostringstream o;
    if (pacers_.empty()) return {};
    o << "# HELP motexd_pacer_frame_lateness_seconds How late live-stream frames were written after their due time, "
         "per pacer thread.\n# TYPE motexd_pacer_frame_lateness_seconds histogram\n";
    for (size_t i = 0; i < pacers_.size(); ++i)
        pacers_[i].frame_lateness.render(o, "motexd_pacer_frame_lateness_seconds",
                                         "pacer=\"" + std::to_string(i) + "\"");
    o << "# HELP motexd_pacer_streams Live streams a pacer thread drives.\n# TYPE motexd_pacer_streams gauge\n";
    for (size_t i = 0; i < pacers_.size(); ++i)
        o << "motexd_pacer_streams{pacer=\"" << i << "\"} " << pacers_[i].streams.load() << '\n';
    o << "# HELP motexd_pacer_bodies Frames response bodies a pacer thread writes (or holds, waiting for a "
         "writer slot).\n# TYPE motexd_pacer_bodies gauge\n";
    for (size_t i = 0; i < pacers_.size(); ++i)
        o << "motexd_pacer_bodies{pacer=\"" << i << "\"} " << pacers_[i].bodies.load() << '\n';
    return o.str();
}

std::string Metrics::render_requests() const {
    std::ostringstream o;
    o << "# HELP motexd_requests_total HTTP requests answered, by status code.\n"
         "# TYPE motexd_requests_total counter\n";
    for (int code = kMinStatus; code <= kMaxStatus; ++code)
        if (uint64_t n = by_status_[size_t(code - kMinStatus)].load(std::memory_order_relaxed))
            o << "motexd_requests_total{code=\"" << code << "\"} " << n << '\n';
    o << "# HELP motexd_http_request_duration_seconds Time from the request's head to its response's last byte "
         "(a stream: its whole life), by route pattern and status class.\n"
         "# TYPE motexd_http_request_duration_seconds histogram\n";
    for (const Route& r : routes_)
        for (size_t c = 0; c < kStatusClasses; ++c) {
            if (r.by_class[c].count() == 0) continue;   // a series appears once it has a request
            const std::string labels = "method=\"" + r.method + "\",route=\"" + r.pattern + "\",status_class=\"" +
                std::to_string(c + 1) + "xx\"";
            r.by_class[c].render(o, "motexd_http_request_duration_seconds", labels);
        }
    return o.str();
}

std::string render_prometheus(const Metrics& m, const MetricsSnapshot& s) {
    std::ostringstream o;
    auto gauge = [&](const char* name, const char* help, auto v) {
        o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " gauge\n" << name << ' ' << v << '\n';
    };
    auto counter = [&](const char* name, const char* help, auto v) {
        o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " counter\n" << name << ' ' << v << '\n';
    };
    render_build_info(o);
    gauge("motexd_sessions", "Live sessions.", s.sessions);
    gauge("motexd_streams_active", "Stream responses being written (live and frames).", m.streams_active.load());
    counter("motexd_streams_total", "Stream responses started.", m.streams_total.load());
    counter("motexd_frames_sent_total", "FRAME messages written (counted 32 at a time and at each END).",
            m.frames_sent.load());
    counter("motexd_sent_bytes_total", "Stream and basis body bytes written.", m.sent_bytes.load());
    o << "# HELP motexd_frames_bodies_total Frames bodies computed (not from the response cache), by how: one "
         "recording pass (up to 4096 frames, within --recorded-bodies-bytes) or played twice (measured, then "
         "written).\n# TYPE motexd_frames_bodies_total counter\n"
      << "motexd_frames_bodies_total{pass=\"recorded\"} " << m.bodies_recorded.load() << '\n'
      << "motexd_frames_bodies_total{pass=\"played_twice\"} " << m.bodies_played_twice.load() << '\n';
    o << "# HELP motexd_stream_frame_lateness_seconds How late live-stream frames were written, after their due "
         "time.\n# TYPE motexd_stream_frame_lateness_seconds histogram\n";
    m.frame_lateness.render(o, "motexd_stream_frame_lateness_seconds", "");
    counter("motexd_streams_over_budget_total",
            "Live streams ended (END limit) because their reader fell behind by more than --stream-send-budget.",
            m.streams_over_budget.load());
    o << m.render_pacers();
    gauge("motexd_open_connections",
          "Client connections open: on a worker, waiting in the idle parker, or streaming from a pacer "
          "(--max-connections).",
          open_connections().load());
    counter("motexd_connections_refused_total", "New connections refused with 503 by --max-connections.",
            refused_connections().load());
    gauge("motexd_idle_connections",
          "Keep-alive or new connections waiting for a request in the idle parker, holding no worker thread.",
          m.idle_connections.load());
    o << "# HELP motexd_worker_wakeups_total Sleeping HTTP worker threads woken for a queued connection, by why: "
         "fewer awake than one per core (awake), or every awake worker held for 2 ms or more (stalled).\n"
         "# TYPE motexd_worker_wakeups_total counter\n"
      << "motexd_worker_wakeups_total{why=\"awake\"} " << m.workers.awake_wakeups.load() << '\n'
      << "motexd_worker_wakeups_total{why=\"stalled\"} " << m.workers.stall_wakeups.load() << '\n';
    counter("motexd_morph_cache_hits_total", "Morph cache hits.", s.morph_hits);
    counter("motexd_morph_cache_misses_total", "Morph cache misses.", s.morph_misses);
    gauge("motexd_morph_cache_bytes", "Bytes held by the morph cache.", s.morph_bytes);
    gauge("motexd_morph_cache_entries", "Transitions held by the morph cache.", s.morph_entries);
    counter("motexd_response_cache_hits_total", "Frames responses served from the response cache.", s.response_hits);
    counter("motexd_response_cache_misses_total", "Frames responses computed (response cache misses).",
            s.response_misses);
    gauge("motexd_response_cache_bytes", "Bytes held by the response cache.", s.response_bytes);
    gauge("motexd_textures", "Textures in the library.", s.textures);
    o << "# HELP motexd_library_reloads_total Library rescans, by trigger (start, signal: SIGHUP, api: POST "
         "/v1/library/reload, watch: inotify, poll: a polled change).\n# TYPE motexd_library_reloads_total counter\n";
    for (auto& [trigger, n] : s.library_reloads)
        o << "motexd_library_reloads_total{trigger=\"" << trigger << "\"} " << n << '\n';
    o << "# HELP motexd_jobs Build jobs by state.\n# TYPE motexd_jobs gauge\n";
    for (const char* st : {"queued", "running", "done", "failed"}) {
        auto it = s.jobs.find(st);
        o << "motexd_jobs{state=\"" << st << "\"} " << (it == s.jobs.end() ? 0 : it->second) << '\n';
    }
    o << m.render_requests();
    render_process_metrics(o);
    return o.str();
}

}   // namespace motex::server
