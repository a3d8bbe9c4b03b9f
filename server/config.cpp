#include "server/config.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <stdexcept>
#include <thread>

#include "server/cors.h"

namespace motex::server {

namespace {

// Every flag has its environment variable, by one rule: --max-frames -> MOTEXD_MAX_FRAMES.
std::string env_name(const std::string& flag) {
    std::string env = "MOTEXD_";
    for (char ch : flag.substr(2)) env += ch == '-' ? '_' : char(std::toupper(static_cast<unsigned char>(ch)));
    return env;
}

template <class T>
CLI::Option* option(CLI::App& app, const std::string& flag, T& value, const std::string& help) {
    return app.add_option(flag, value, help)->envname(env_name(flag));
}

// A setting with a default (shown in --help).
template <class T>
CLI::Option* tunable(CLI::App& app, const std::string& flag, T& value, const std::string& help) {
    return option(app, flag, value, help)->capture_default_str();
}

// A setting with a default that must be > 0.
template <class T>
CLI::Option* positive(CLI::App& app, const std::string& flag, T& value, const std::string& help) {
    return tunable(app, flag, value, help)->check(CLI::PositiveNumber);
}

}   // namespace

size_t default_pacers() { return std::max<size_t>(1, std::thread::hardware_concurrency()); }

size_t worker_threads(const Config& c) {
    if (c.threads) return c.threads;
    return c.pacers > 0 ? 64 : 1100;
}

// One line per flag, as a table (clang-format would wrap the long help texts into look-alike runs).
// clang-format off
void add_options(CLI::App& app, Config& c) {
    option(app, "--library", c.library_dir, "Directory of .mtex textures (id = file stem)")->required();
    tunable(app, "--host", c.host, "Address to listen on");
    tunable(app, "--port", c.port, "Port (0: ephemeral)");
    option(app, "--token-file", c.token_file, "File holding the bearer token for write endpoints");
    app.add_flag("--demo", c.demo, "Build the demo textures (flag, tree) into the library if missing")->envname(env_name("--demo"));
    option(app, "--web-root", c.web_root, "Static viewer directory served at /");
    option(app, "--port-file", c.port_file, "Write the bound port to this file");
    option(app, "--cursor-key-file", c.cursor_key_file, "File holding the cursors' MAC key (>= 16 bytes), the same on every replica; without it a random key: cursors resume only on this process");
    option(app, "--cors-origins", c.cors_origins,
           "Page origins allowed to read the API from a browser: comma list of scheme://host[:port], "
           "or *; default none (no CORS headers). Writes still need the token")
        ->check(
            [](const std::string& v) {
                try {
                    CorsPolicy::parse(v);
                    return std::string();
                } catch (const std::invalid_argument& e) {
                    return std::string(e.what());
                }
            },
            "ORIGINS");
    tunable(app, "--library-watch", c.library_watch, "Rescan the library when its directory changes (inotify): on or off")->check(CLI::IsMember({"on", "off"}));
    tunable(app, "--library-poll", c.library_poll, "Seconds between polling rescans of the library (size, mtime, inode): 0 = only when inotify is off or unavailable or the library is on a network filesystem (then 1 s); < 0 = never");

    positive(app, "--max-frames", c.max_frames, "Max n of a frames request");
    positive(app, "--max-fps", c.max_fps, "Max live stream fps");
    positive(app, "--min-fps", c.min_fps, "Min live stream fps");
    tunable(app, "--max-sessions", c.max_sessions, "Max live sessions");
    tunable(app, "--max-connections", c.max_connections, "Max open client connections, idle, requesting or streaming (0: the open-file limit - 256); a new one above it gets 503 and is closed");
    tunable(app, "--max-streams", c.max_streams, "Max concurrent stream responses, live and frames (503 above it; with --pacers 0 also capped at threads - 64); each holds a file descriptor");
    tunable(app, "--max-upload-bytes", c.max_upload_bytes, "Max upload body size");
    positive(app, "--max-upload-frames", c.max_upload_frames, "Max frames an upload may build");
    positive(app, "--max-upload-vertices", c.max_upload_vertices, "Max vertices of an upload's mesh");
    positive(app, "--max-upload-seconds", c.max_upload_seconds, "Max duration of an upload's animation, seconds");
    positive(app, "--max-upload-output-bytes", c.max_upload_output_bytes, "Max bytes of an upload's positions and cost matrix (F x V x 12 + F^2 x 4)");
    positive(app, "--session-idle-timeout", c.session_idle_timeout, "Seconds before an idle session expires");
    tunable(app, "--threads", c.threads, "HTTP worker threads: requests served at once (0: 64 with pacers, where idle connections and live streams hold none; 1100 with --pacers 0, where each holds one)");
    tunable(app, "--pacers", c.pacers, "Pacer threads: event loops that write every live stream's frames when due (default: one per core; 0: each live stream holds a worker thread)");
    positive(app, "--max-mux-instances", c.max_mux_instances, "Max instances of one multiplexed live stream (/v1/textures/{id}/streams; <= 65535); it takes one stream slot");
    positive(app, "--stream-send-budget", c.stream_send_budget, "Bytes of a live stream its reader has not taken (the socket's send queue plus motexd's); a reader that falls further behind gets END limit with its cursor (pacers only)");
    tunable(app, "--morph-cache-bytes", c.morph_cache_bytes, "Shared morph cache size");
    positive(app, "--max-morph-computations", c.max_morph_computations, "Transitions computed at once; others wait (up to 10 s, then fail)");
    tunable(app, "--recorded-bodies-bytes", c.recorded_bodies_bytes, "Frames bodies of up to 4096 frames recorded in one pass (their own bytes and part lists), in flight at once; beyond it a body is played twice (0: always)");
    tunable(app, "--response-cache-bytes", c.response_cache_bytes, "Cache of repeated frames responses, bytes (0: off; cached from a body's second request)");
    positive(app, "--read-timeout", c.read_timeout, "Socket read timeout, seconds");
    positive(app, "--write-timeout", c.write_timeout, "Socket write timeout, seconds");
    positive(app, "--keep-alive-timeout", c.keep_alive_timeout, "Idle keep-alive timeout, seconds");
    tunable(app, "--body-lowat-kb", c.body_lowat_kb, "Unsent bytes (KiB) the kernel queues for a connection a frames body is on (TCP_NOTSENT_LOWAT; 0: the kernel's default); bytes in flight still grow with the path")->check(CLI::Range(0, 65536));
    tunable(app, "--keep-alive-wait-ms", c.keep_alive_wait_ms, "After a response, how long its worker waits for the connection's next request before parking it (only while no connection waits for a worker; 0: park at once)")->check(CLI::Range(0, 100));
    positive(app, "--keep-alive-requests", c.keep_alive_requests, "Requests per keep-alive connection");
    tunable(app, "--max-active-writers", c.max_active_writers, "Frames responses writing their bodies at once (0: no limit); others wait their turn");
    positive(app, "--job-threads", c.job_threads, "Concurrent texture builds");
    tunable(app, "--build-threads", c.build_threads, "Threads per build (0: all cores)");
    tunable(app, "--shutdown-grace", c.shutdown_grace, "Seconds streams get to end on shutdown");
    tunable(app, "--retry-after", c.retry_after, "Retry-After seconds sent with 503");

    positive(app, "--max-header-bytes", c.max_header_bytes, "Max request head bytes (431 over it)");
    positive(app, "--max-header-count", c.max_header_count, "Max header fields per request (431 over it)");
    positive(app, "--max-body-bytes", c.max_body_bytes, "Max request body but uploads, chunked too (413 over it)");
    positive(app, "--header-timeout", c.header_timeout, "Seconds a client gets to send a whole request head");
    tunable(app, "--max-waiting-connections", c.max_waiting_connections, "Idle or head-sending connections before those waiting over 1 s are closed (0: threads/2)");
    positive(app, "--max-ranges", c.max_ranges, "Max ranges in one Range header (more: ignored, 200)");
    tunable(app, "--max-sessions-per-client", c.max_sessions_per_client, "Max live sessions per client address (0: no limit)");
    positive(app, "--max-glb-bytes", c.max_glb_bytes, "Max bytes of a frames?format=glb answer (source frames as morph targets + weights per frame)");
}
// clang-format on

}   // namespace motex::server
