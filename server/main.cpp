// motexd: holds a library of motion textures in memory and streams endless random animation
// from them over HTTP. See proto/openapi.yaml (endpoints) and proto/STREAM.md (wire format).
//
// Signals: SIGTERM / SIGINT shut down gracefully (readyz turns 503, new streams get 503, every
// live stream sends END "shutdown" with its cursor, then the listener closes and motexd exits 0);
// SIGHUP rescans the library directory.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <httplib.h>
#include <iostream>
#include <malloc.h>
#include <mutex>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

#include "core/runtime/cursor.h"
#include "core/runtime/morph_cache.h"
#include "server/config.h"
#include "server/http_api.h"
#include "server/http_server.h"
#include "server/jobs.h"
#include "server/library.h"
#include "server/library_watch.h"
#include "server/metrics.h"
#include "server/pacer.h"
#include "server/sessions.h"
#include "server/streaming.h"

namespace fs = std::filesystem;
using namespace motex::server;

namespace {

std::mutex log_mutex;

void write_stderr(const char* p, size_t n) {
    while (n > 0) {
        const ssize_t w = ::write(STDERR_FILENO, p, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return;
        p += w;
        n -= size_t(w);
    }
}

// A line is built first and goes out in one write(2). Up to PIPE_BUF bytes a write reaches a pipe
// or a file whole, so such lines need no lock: a lock held across the syscall (as fprintf+fflush
// under one was) made every thread that logs a request queue on it. Longer lines are written under
// the lock (only a short line could then land between two pieces of one, on a pipe).
void log_line(const std::string& msg) {
    auto now = std::chrono::system_clock::now();
    std::time_t t = std::chrono::system_clock::to_time_t(now);
    auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
    std::tm tm{};
    gmtime_r(&t, &tm);
    char ts[32];
    std::strftime(ts, sizeof ts, "%Y-%m-%dT%H:%M:%S", &tm);
    char head[64];
    const int h = std::snprintf(head, sizeof head, "%s.%03dZ motexd: ", ts, int(ms));
    std::string line;
    line.reserve(size_t(h) + msg.size() + 1);
    line.append(head, size_t(h));
    line.append(msg.c_str());   // up to a NUL, as %s printed it
    line += '\n';
    if (line.size() <= PIPE_BUF) return write_stderr(line.data(), line.size());
    std::lock_guard lock(log_mutex);
    write_stderr(line.data(), line.size());
}

std::string trim(std::string s) {
    const char* ws = " \t\r\n";
    s.erase(0, s.find_first_not_of(ws));
    s.erase(s.find_last_not_of(ws) + 1);
    return s;
}

void write_port_file(const std::string& path, int port) {
    std::string tmp = path + ".tmp";
    {
        std::ofstream f(tmp, std::ios::trunc);
        f << port << "\n";
    }
    fs::rename(tmp, path);
}

template <class F>
void set_timeout(double seconds, F f) {
    auto sec = time_t(seconds);
    f(sec, time_t((seconds - double(sec)) * 1e6));
}

}   // namespace

int main(int argc, char** argv) {
    Config cfg;
    CLI::App app{"motexd: streams endless random animation from motion textures"};
    add_options(app, cfg);
    CLI11_PARSE(app, argc, argv);

    if (cfg.min_fps > cfg.max_fps) {
        std::cerr << "motexd: --min-fps is above --max-fps\n";
        return 2;
    }

    // Frames responses batch ~256 KiB per write into a per-response buffer. With glibc's dynamic
    // thresholds those buffers were mmapped or trimmed and faulted in again on every request
    // (page faults and zeroing: ~4% of motexd's CPU at 1,000 connections); fixed thresholds keep
    // freed buffers in the arenas for the next response.
    mallopt(M_MMAP_THRESHOLD, 4 << 20);
    mallopt(M_TRIM_THRESHOLD, 64 << 20);

    // Signals go to one thread (sigwait); every thread created from here inherits the mask.
    std::signal(SIGPIPE, SIG_IGN);
    // A shell's background job inherits SIGINT ignored, and an ignored signal never reaches
    // sigwait: install a handler (never run: the signals stay blocked) for each of them.
    for (int s : {SIGTERM, SIGINT, SIGHUP, SIGUSR1}) std::signal(s, [](int) {});
    sigset_t sigs;
    sigemptyset(&sigs);
    for (int s : {SIGTERM, SIGINT, SIGHUP, SIGUSR1}) sigaddset(&sigs, s);
    pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

    // Every stream holds a socket: take the hard limit on open files (as nginx's
    // worker_rlimit_nofile), so --max-streams is not cut short by a low default soft limit.
    if (rlimit rl{}; ::getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur < rl.rlim_max) {
        rl.rlim_cur = rl.rlim_max;
        ::setrlimit(RLIMIT_NOFILE, &rl);
    }

    try {
        fs::path dir = cfg.library_dir;
        if (!fs::exists(dir)) {
            log_line("creating library directory " + dir.string());
            fs::create_directories(dir);
        }
        if (cfg.demo) ensure_demo_textures(dir, log_line);

        std::optional<std::string> token;
        if (!cfg.token_file.empty()) {
            std::ifstream f(cfg.token_file, std::ios::binary);
            if (!f) {
                std::cerr << "motexd: cannot read --token-file " << cfg.token_file << "\n";
                return 2;
            }
            std::string t((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
            t = trim(t);
            if (t.empty()) {
                std::cerr << "motexd: --token-file " << cfg.token_file << " is empty\n";
                return 2;
            }
            token = t;
        } else {
            log_line("no --token-file: write endpoints are disabled");
        }

        remove_stale_files(dir, log_line);

        // Cursors are MACed: replicas that resume each other's cursors share the key file.
        if (!cfg.cursor_key_file.empty()) {
            try {
                motex::set_cursor_key(motex::read_cursor_key_file(cfg.cursor_key_file));
            } catch (const std::exception& e) {
                std::cerr << "motexd: --cursor-key-file: " << e.what() << "\n";
                return 2;
            }
        } else {
            motex::set_cursor_key(motex::random_cursor_key());
            log_line("no --cursor-key-file: random cursor key; cursors will not resume on other replicas");
        }

        Library library(dir, log_line);
        auto r = library.reload(ReloadTrigger::Start);
        log_line("library " + dir.string() + ": " + std::to_string(r.loaded) + " textures loaded, " +
                 std::to_string(r.failed) + " skipped");

        // Other replicas (and operators) write the same directory: follow it (server/library_watch.h).
        LibraryWatch watch(library, WatchOptions{cfg.library_watch == "on", cfg.library_poll}, log_line);

        auto cache = std::make_shared<motex::MorphCache>(cfg.morph_cache_bytes, cfg.max_morph_computations);
        Metrics metrics;
        Shutdown shutdown;
        Sessions sessions(cfg.max_sessions, cfg.session_idle_timeout, cfg.retry_after, cfg.max_sessions_per_client);
        JobQueue jobs(cfg.job_threads, log_line, dir / ".jobs");   // states shared with the other replicas

        WriterGate writers(cfg.max_active_writers);
        ResponseCache responses(cfg.response_cache_bytes);
        HttpApi api({cfg, library, sessions, jobs, metrics, cache, shutdown, token, find_web_root(cfg.web_root),
                     log_line, &writers, &responses});

        // Live streams leave their worker for a pacer once their HELLO is out, frames bodies once
        // their head is (server/pacer.h); the pacers' bodies share the writer gate with workers'.
        std::unique_ptr<PacerPool> pacers;
        if (cfg.pacers > 0)
            pacers = std::make_unique<PacerPool>(
                PacerOptions{cfg.pacers, cfg.stream_send_budget, cfg.write_timeout, &writers}, metrics, shutdown,
                log_line);

        HttpServer svr;
        svr.set_pacers(pacers.get());
        // Connections and streams are separate limits: a stream is one connection, but idle
        // keep-alive and requesting connections are not streams. Every connection is a file.
        size_t max_connections = cfg.max_connections;
        if (max_connections == 0) {
            rlimit rl{};
            max_connections = ::getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur > 512
                ? size_t(rl.rlim_cur) - 256
                : 0;
        }
        svr.set_max_connections(max_connections);
        const size_t pool = worker_threads(cfg);
        svr.set_workers(pool, cfg.pacers > 0,
                        &metrics.idle_connections,   // with pacers, idle connections wait in a parker
                        &metrics.workers);
        set_timeout(cfg.read_timeout, [&](time_t s, time_t us) { svr.set_read_timeout(s, us); });
        set_timeout(cfg.write_timeout, [&](time_t s, time_t us) { svr.set_write_timeout(s, us); });
        svr.set_idle_timeout(cfg.keep_alive_timeout);
        svr.set_keep_alive_wait(cfg.keep_alive_wait_ms);
        svr.set_body_lowat(cfg.body_lowat_kb << 10);
        svr.set_keep_alive_max_count(cfg.keep_alive_requests);
        svr.set_payload_max_length(cfg.max_upload_bytes);
        svr.set_tcp_nodelay(true);
        ConnectionLimits limits;
        limits.head.max_header_bytes = cfg.max_header_bytes;
        limits.head.max_header_count = cfg.max_header_count;
        limits.head.max_body_bytes = cfg.max_body_bytes;
        limits.head.max_upload_bytes = cfg.max_upload_bytes;
        limits.header_timeout = cfg.header_timeout;
        limits.max_waiting = cfg.max_waiting_connections ? cfg.max_waiting_connections : std::max<size_t>(1, pool / 2);
        svr.set_connection_limits(limits);
        svr.set_log(log_line);
        api.install(svr);

        int port = cfg.port;
        if (port == 0) {
            port = svr.bind_to_any_port(cfg.host);
            if (port <= 0) {
                std::cerr << "motexd: cannot bind " << cfg.host << ":0\n";
                return 1;
            }
        } else if (!svr.bind_to_port(cfg.host, port)) {
            std::cerr << "motexd: cannot bind " << cfg.host << ":" << port << "\n";
            return 1;
        }
        ::listen(svr.listen_socket(), 1024);   // httplib listens with a backlog of 5

        std::atomic<bool> exiting{false};
        std::thread signals([&] {
            for (;;) {
                int sig = 0;
                if (sigwait(&sigs, &sig) != 0) continue;
                if (exiting) return;
                if (sig == SIGHUP) {
                    auto rr = library.reload(ReloadTrigger::Signal);
                    log_line("SIGHUP: library reload: " + std::to_string(rr.loaded) + " loaded, " +
                             std::to_string(rr.removed) + " removed, " + std::to_string(rr.failed) + " failed");
                    continue;
                }
                if (sig == SIGUSR1) continue;
                log_line(std::string("received ") + (sig == SIGINT ? "SIGINT" : "SIGTERM") + ", shutting down");
                api.set_ready(false);
                shutdown.trigger();   // live streams send END "shutdown" at once
                auto deadline =
                    std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(cfg.shutdown_grace * 1000));
                while (metrics.streams_active > 0 && std::chrono::steady_clock::now() < deadline)
                    std::this_thread::sleep_for(std::chrono::milliseconds(10));
                if (metrics.streams_active > 0)
                    log_line(std::to_string(metrics.streams_active.load()) +
                             " streams still open after the grace period");
                svr.stop();
                return;
            }
        });

        if (!cfg.port_file.empty()) write_port_file(cfg.port_file, port);
        api.set_ready(true);
        std::fprintf(stderr, "motexd listening on %s:%d\n", cfg.host.c_str(), port);
        std::fflush(stderr);
        log_line("limits: " + (max_connections ? std::to_string(max_connections) : std::string("unlimited")) +
                 " connections, " + std::to_string(api.stream_limit()) + " streams, " +
                 std::to_string(cfg.max_sessions) + " sessions, " + std::to_string(pool) + " threads, " +
                 std::to_string(cfg.pacers) + " pacers");

        bool ok = svr.listen_after_bind();
        if (pacers) pacers->stop();   // streams still open after the grace are closed here
        exiting = true;
        pthread_kill(signals.native_handle(), SIGUSR1);
        signals.join();
        log_line(ok || shutdown.stopping() ? "stopped" : "listener failed");
        return (ok || shutdown.stopping()) ? 0 : 1;
    } catch (const std::exception& e) {
        std::cerr << "motexd: " << e.what() << "\n";
        return 1;
    }
}
