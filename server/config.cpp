#include "server/config.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <stdexcept>
#include <thread>

#include "server/cors.h"

namespace motex::server {

size_t default_pacers() { return std::max<size_t>(1, std::thread::hardware_concurrency()); }

void add_options(CLI::App& app, Config& c) {
    app.add_option("--library", c.library_dir, "Directory of .mtex textures (id = file stem)")
        ->required()
        ->envname("MOTEXD_LIBRARY");
    app.add_option("--host", c.host, "Address to listen on")->envname("MOTEXD_HOST")->capture_default_str();
    app.add_option("--port", c.port, "Port (0: ephemeral)")->envname("MOTEXD_PORT")->capture_default_str();
    app.add_option("--token-file", c.token_file, "File holding the bearer token for write endpoints")
        ->envname("MOTEXD_TOKEN_FILE");
    app.add_flag("--demo", c.demo, "Build the demo textures (flag, tree) into the library if missing")
        ->envname("MOTEXD_DEMO");
    app.add_option("--web-root", c.web_root, "Static viewer directory served at /")->envname("MOTEXD_WEB_ROOT");
    app.add_option("--port-file", c.port_file, "Write the bound port to this file")->envname("MOTEXD_PORT_FILE");
    app.add_option("--cursor-key-file", c.cursor_key_file,
                   "File holding the cursors' MAC key (>= 16 bytes), the same on every replica; "
                   "without it a random key: cursors resume only on this process")
        ->envname("MOTEXD_CURSOR_KEY_FILE");
    app.add_option("--cors-origins", c.cors_origins,
                   "Page origins allowed to read the API from a browser: comma list of scheme://host[:port], "
                   "or *; default none (no CORS headers). Writes still need the token")
        ->envname("MOTEXD_CORS_ORIGINS")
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

    app.add_option("--max-frames", c.max_frames, "Max n of a frames request")
        ->envname("MOTEXD_MAX_FRAMES")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-fps", c.max_fps, "Max live stream fps")
        ->envname("MOTEXD_MAX_FPS")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--min-fps", c.min_fps, "Min live stream fps")
        ->envname("MOTEXD_MIN_FPS")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-sessions", c.max_sessions, "Max live sessions")
        ->envname("MOTEXD_MAX_SESSIONS")
        ->capture_default_str();
    app.add_option("--max-streams", c.max_streams,
                   "Max concurrent stream responses, live and frames (503 above it; with --pacers 0 also capped at "
                   "threads - 64); each holds a file descriptor")
        ->envname("MOTEXD_MAX_STREAMS")
        ->capture_default_str();
    app.add_option("--max-upload-bytes", c.max_upload_bytes, "Max upload body size")
        ->envname("MOTEXD_MAX_UPLOAD_BYTES")
        ->capture_default_str();
    app.add_option("--max-upload-frames", c.max_upload_frames, "Max frames an upload may build")
        ->envname("MOTEXD_MAX_UPLOAD_FRAMES")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-upload-vertices", c.max_upload_vertices, "Max vertices of an upload's mesh")
        ->envname("MOTEXD_MAX_UPLOAD_VERTICES")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-upload-seconds", c.max_upload_seconds, "Max duration of an upload's animation, seconds")
        ->envname("MOTEXD_MAX_UPLOAD_SECONDS")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-upload-output-bytes", c.max_upload_output_bytes,
                   "Max bytes of an upload's positions and cost matrix (F x V x 12 + F^2 x 4)")
        ->envname("MOTEXD_MAX_UPLOAD_OUTPUT_BYTES")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--session-idle-timeout", c.session_idle_timeout, "Seconds before an idle session expires")
        ->envname("MOTEXD_SESSION_IDLE_TIMEOUT")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--threads", c.threads,
                   "HTTP worker threads: connections served at once, idle keep-alive ones included (a live "
                   "stream leaves its worker for a pacer; with --pacers 0 it holds one)")
        ->envname("MOTEXD_THREADS")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--pacers", c.pacers,
                   "Pacer threads: event loops that write every live stream's frames when due (default: one per "
                   "core; 0: each live stream holds a worker thread)")
        ->envname("MOTEXD_PACERS")
        ->capture_default_str();
    app.add_option("--stream-send-budget", c.stream_send_budget,
                   "Bytes of a live stream its reader has not taken (the socket's send queue plus motexd's); a "
                   "reader that falls further behind gets END limit with its cursor (pacers only)")
        ->envname("MOTEXD_STREAM_SEND_BUDGET")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--morph-cache-bytes", c.morph_cache_bytes, "Shared morph cache size")
        ->envname("MOTEXD_MORPH_CACHE_BYTES")
        ->capture_default_str();
    app.add_option("--max-morph-computations", c.max_morph_computations,
                   "Transitions computed at once; others wait (up to 10 s, then fail)")
        ->envname("MOTEXD_MAX_MORPH_COMPUTATIONS")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--response-cache-bytes", c.response_cache_bytes,
                   "Cache of repeated frames responses, bytes (0: off; cached from a body's second request)")
        ->envname("MOTEXD_RESPONSE_CACHE_BYTES")
        ->capture_default_str();
    app.add_option("--read-timeout", c.read_timeout, "Socket read timeout, seconds")
        ->envname("MOTEXD_READ_TIMEOUT")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--write-timeout", c.write_timeout, "Socket write timeout, seconds")
        ->envname("MOTEXD_WRITE_TIMEOUT")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--keep-alive-timeout", c.keep_alive_timeout, "Idle keep-alive timeout, seconds")
        ->envname("MOTEXD_KEEP_ALIVE_TIMEOUT")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--keep-alive-requests", c.keep_alive_requests, "Requests per keep-alive connection")
        ->envname("MOTEXD_KEEP_ALIVE_REQUESTS")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-active-writers", c.max_active_writers,
                   "Frames responses writing their bodies at once (0: no limit); others wait their turn")
        ->envname("MOTEXD_MAX_ACTIVE_WRITERS")
        ->capture_default_str();
    app.add_option("--job-threads", c.job_threads, "Concurrent texture builds")
        ->envname("MOTEXD_JOB_THREADS")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--build-threads", c.build_threads, "Threads per build (0: all cores)")
        ->envname("MOTEXD_BUILD_THREADS")
        ->capture_default_str();
    app.add_option("--shutdown-grace", c.shutdown_grace, "Seconds streams get to end on shutdown")
        ->envname("MOTEXD_SHUTDOWN_GRACE")
        ->capture_default_str();
    app.add_option("--retry-after", c.retry_after, "Retry-After seconds sent with 503")
        ->envname("MOTEXD_RETRY_AFTER")
        ->capture_default_str();

    app.add_option("--max-header-bytes", c.max_header_bytes, "Max request head bytes (431 over it)")
        ->envname("MOTEXD_MAX_HEADER_BYTES")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-header-count", c.max_header_count, "Max header fields per request (431 over it)")
        ->envname("MOTEXD_MAX_HEADER_COUNT")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-body-bytes", c.max_body_bytes, "Max request body but uploads, chunked too (413 over it)")
        ->envname("MOTEXD_MAX_BODY_BYTES")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--header-timeout", c.header_timeout, "Seconds a client gets to send a whole request head")
        ->envname("MOTEXD_HEADER_TIMEOUT")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-waiting-connections", c.max_waiting_connections,
                   "Idle or head-sending connections before those waiting over 1 s are closed (0: threads/2)")
        ->envname("MOTEXD_MAX_WAITING_CONNECTIONS")
        ->capture_default_str();
    app.add_option("--max-ranges", c.max_ranges, "Max ranges in one Range header (more: ignored, 200)")
        ->envname("MOTEXD_MAX_RANGES")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-sessions-per-client", c.max_sessions_per_client,
                   "Max live sessions per client address (0: no limit)")
        ->envname("MOTEXD_MAX_SESSIONS_PER_CLIENT")
        ->capture_default_str();
    app.add_option("--max-glb-bytes", c.max_glb_bytes,
                   "Max bytes of a frames?format=glb answer (source frames as morph targets + weights per frame)")
        ->envname("MOTEXD_MAX_GLB_BYTES")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
}

}   // namespace motex::server
