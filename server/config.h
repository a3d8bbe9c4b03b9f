// motexd configuration: every limit, settable by flag and by environment (MOTEXD_<NAME>).
// Flags win over the environment; both win over the defaults here.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace CLI {
class App;
}

namespace motex::server {

// The default --pacers: one per core.
size_t default_pacers();
// The worker pool --threads asks for, or by default: 64 with pacers (idle connections and live
// streams hold no worker, so workers only serve requests), 1100 with --pacers 0 (each idle
// connection and each live stream holds one).
struct Config;
size_t worker_threads(const Config& c);

struct Config {
    // Where and what to serve.
    std::string library_dir;
    std::string host = "127.0.0.1";
    int port = 8080;
    std::string token_file;        // empty: write endpoints disabled (403)
    bool demo = false;             // build flag.mtex / tree.mtex into the library if missing
    std::string web_root;          // static viewer; empty: MOTEX_WEB_ROOT / <exe>/../web/dist / source tree
    std::string port_file;         // write the bound port here (for --port 0)
    std::string cursor_key_file;   // MAC key of cursors, shared by replicas; empty: a random key per process
    std::string cors_origins;      // page origins allowed to read /v1 (comma list, "*"); empty: no CORS (server/cors.h)
    // Converging with other writers of the library (server/library_watch.h).
    std::string library_watch = "on";   // inotify on the library directory: on | off
    double library_poll = 0;   // polling rescan, seconds (0: only without inotify or on a network fs; < 0: never)

    // Limits.
    int64_t max_frames = 10000;   // n of frames?n=N
    double max_fps = 120;
    double min_fps = 1;
    size_t max_sessions = 10000;
    size_t max_connections = 0;   // open client connections (0: the open-file limit - 256)
    size_t max_streams = 20000;   // concurrent stream responses (live + frames); --pacers 0: capped at threads - 64
    size_t max_upload_bytes = size_t(512) << 20;
    // What one upload may build (checked before the loader allocates; core/io/load_limits.h).
    uint64_t max_upload_frames = 5000;
    uint64_t max_upload_vertices = 1000000;
    double max_upload_seconds = 600;
    uint64_t max_upload_output_bytes = uint64_t(1) << 30;   // positions + cost matrix: F x V x 12 + F^2 x 4
    double session_idle_timeout = 300;                      // seconds
    size_t threads = 0;                 // HTTP worker pool, one per request being served (0: worker_threads())
    size_t pacers = default_pacers();   // event-loop threads driving live streams (0: workers do)
    size_t stream_send_budget = size_t(1) << 20;   // bytes of a live stream its reader has not taken (socket
                                                   // send queue + motexd's); over it the stream ends (END limit)
    size_t max_mux_instances = 1024;               // instances of one multiplexed stream (STREAM.md)
    size_t morph_cache_bytes = size_t(256) << 20;
    size_t max_morph_computations = 4;                 // transitions computed at once (core/runtime/morph_cache.h)
    size_t response_cache_bytes = size_t(64) << 20;    // repeated frames responses (0: off)
    size_t recorded_bodies_bytes = size_t(64) << 20;   // frames bodies recorded in one pass, in flight (0: never)
    double read_timeout = 10;                          // seconds
    double write_timeout = 10;                         // seconds; a reader stalled this long is dropped
    double keep_alive_timeout = 5;                     // seconds
    // TCP_NOTSENT_LOWAT of a connection once a frames body goes on it: unsent bytes the kernel
    // queues for it (0: the kernel's default, unbounded). In-flight bytes still grow with the
    // path's bandwidth-delay product, so a long path is not slowed; BENCHMARKS.md, "Body send
    // queue".
    size_t body_lowat_kb = 128;
    int keep_alive_wait_ms = 2;   // a worker waits this long for a keep-alive client's next request before parking it
    size_t keep_alive_requests = 1000;   // httplib's default, 5, makes busy clients reconnect constantly
    size_t max_active_writers = 32;      // frames response bodies written at once (0: no limit); the
                                         // rest wait, so unread bytes in socket buffers stay bounded
    size_t job_threads = 1;              // concurrent texture builds
    int build_threads = 0;               // threads per build (0: all cores)
    double shutdown_grace = 5;           // seconds streams get to send END on shutdown
    int retry_after = 5;                 // Retry-After seconds on 503

    // Hostile clients (server/request_head.h, server/http_server.h, server/ranged_body.h).
    size_t max_header_bytes = 64 << 10;        // a request head (request line + fields): over it 431
    size_t max_header_count = 100;             // header fields per request: over it 431
    size_t max_body_bytes = 1 << 20;           // request bodies but uploads (chunked too): over it 413
    double header_timeout = 10;                // seconds from a head's first byte to its end
    size_t max_waiting_connections = 0;        // idle / head-sending connections before the oldest are
                                               // closed after 1 s (0: threads / 2)
    size_t max_ranges = 16;                    // range-specs in one Range header (more: ignored, 200)
    size_t max_sessions_per_client = 1000;     // live sessions per client address (0: no limit)
    size_t max_glb_bytes = size_t(16) << 20;   // estimated size of a frames?format=glb answer (over: 413);
                                               // built in memory: a few times this at its peak
};

// Registers every option on `app` (with its MOTEXD_* environment variable).
void add_options(CLI::App& app, Config& config);

}   // namespace motex::server
