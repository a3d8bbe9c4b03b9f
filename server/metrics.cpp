#include "server/metrics.h"

#include <sstream>

namespace motex::server {

void Metrics::count_request(int status) {
    std::lock_guard lock(mutex_);
    ++requests_[status];
}

std::map<int, uint64_t> Metrics::requests() const {
    std::lock_guard lock(mutex_);
    return requests_;
}

std::string render_prometheus(const Metrics& m, const MetricsSnapshot& s) {
    std::ostringstream o;
    auto gauge = [&](const char* name, const char* help, auto v) {
        o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " gauge\n" << name << ' ' << v << '\n';
    };
    auto counter = [&](const char* name, const char* help, auto v) {
        o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " counter\n" << name << ' ' << v << '\n';
    };
    gauge("motexd_sessions", "Live sessions.", s.sessions);
    gauge("motexd_streams_active", "Stream responses being written (live and frames).", m.streams_active.load());
    counter("motexd_streams_total", "Stream responses started.", m.streams_total.load());
    counter("motexd_frames_sent_total", "FRAME messages written.", m.frames_sent.load());
    counter("motexd_bytes_sent_total", "Stream bytes written.", m.bytes_sent.load());
    counter("motexd_morph_cache_hits_total", "Morph cache hits.", s.morph_hits);
    counter("motexd_morph_cache_misses_total", "Morph cache misses.", s.morph_misses);
    gauge("motexd_morph_cache_bytes", "Bytes held by the morph cache.", s.morph_bytes);
    gauge("motexd_morph_cache_entries", "Transitions held by the morph cache.", s.morph_entries);
    counter("motexd_response_cache_hits_total", "Frames responses served from the response cache.", s.response_hits);
    counter("motexd_response_cache_misses_total", "Frames responses computed (response cache misses).",
            s.response_misses);
    gauge("motexd_response_cache_bytes", "Bytes held by the response cache.", s.response_bytes);
    gauge("motexd_textures", "Textures in the library.", s.textures);
    o << "# HELP motexd_jobs Build jobs by state.\n# TYPE motexd_jobs gauge\n";
    for (const char* st : {"queued", "running", "done", "failed"}) {
        auto it = s.jobs.find(st);
        o << "motexd_jobs{state=\"" << st << "\"} " << (it == s.jobs.end() ? 0 : it->second) << '\n';
    }
    o << "# HELP motexd_requests_total HTTP requests by status code.\n# TYPE motexd_requests_total counter\n";
    for (auto& [code, n] : m.requests()) o << "motexd_requests_total{code=\"" << code << "\"} " << n << '\n';
    return o.str();
}

}   // namespace motex::server
