// motex play URL [--fps F] [--seconds T] [--seed S]
//
// Connects to a live stream (a texture URL, a texture stream URL, or a session's stream URL),
// decodes every frame with Draco, and prints once a second: frames/s, bytes/s, transitions
// seen, the current source frame and lateness (arrival minus the ideal schedule, which starts
// at the first frame of each connection). A dropped connection is resumed with the last cursor
// (sessions resume from their own state); Ctrl-C or --seconds ends it with a summary.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <vector>

#include "cli/commands.h"
#include "cli/stream_client.h"
#include "cli/stream_options.h"
#include "proto/frame_decoder.h"
#include "core/format/draco_codec.h"

namespace motex::cli {

namespace {

using namespace motex::client;
using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) { g_interrupted = 1; }

struct PlayOpts : StreamArgs {
    double fps = 0;
    double seconds = 0;
};

Url stream_url(const PlayOpts& o, Target& target) {
    Url u = command_url(o.url, Reads::Stream, target);
    if (!o.encoding.empty()) u.set("encoding", o.encoding);
    if (o.fps > 0) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%g", o.fps);
        u.set("fps", buf);
    }
    set_seed(u, target, o.seed);
    return u;
}

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return 0;
    size_t k = std::min(v.size() - 1, size_t(p * double(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return v[k];
}

std::string human_bytes(double b) {
    char buf[32];
    if (b >= 1 << 20)
        std::snprintf(buf, sizeof buf, "%.2f MiB", b / (1 << 20));
    else if (b >= 1024)
        std::snprintf(buf, sizeof buf, "%.1f KiB", b / 1024);
    else
        std::snprintf(buf, sizeof buf, "%.0f B", b);
    return buf;
}

void run_play(const PlayOpts& o) {
    Target target;
    Url first = stream_url(o, target);
    const bool session = target.kind == Endpoint::SessionStream;

    g_interrupted = 0;
    struct sigaction sa {
    }, old_int{}, old_term{};
    sa.sa_handler = on_sigint;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    struct Restore {
        struct sigaction a, b;
        ~Restore() {
            sigaction(SIGINT, &a, nullptr);
            sigaction(SIGTERM, &b, nullptr);
        }
    } restore{old_int, old_term};

    const auto t_begin = Clock::now();
    const auto deadline = o.seconds > 0
        ? t_begin + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds))
        : Clock::time_point::max();
    auto keep_going = [&] { return !g_interrupted && Clock::now() < deadline; };

    // Totals and the current one-second window.
    uint64_t frames = 0, bytes = 0, transitions = 0, synthesized = 0, connections = 0;
    uint64_t win_frames = 0, win_bytes = 0, win_transitions = 0;
    double win_late_max = 0, last_late = 0;
    std::vector<double> lateness;   // ms, every frame (a few MB for hours of play)
    uint32_t source_frame = proto::kNone;
    uint32_t vertices = 0;
    double fps = 0;
    std::string texture;
    // Per connection schedule.
    bool new_connection = true;
    Clock::time_point sched_start{};
    uint64_t sched_index = 0;
    auto win_start = Clock::now();
    uint64_t ticks = 0;

    auto print_window = [&](Clock::time_point now) {
        double dt = std::chrono::duration<double>(now - win_start).count();
        if (dt <= 0) return;
        ++ticks;
        if (!o.quiet) {
            char src[16];
            if (source_frame == proto::kNone)
                std::snprintf(src, sizeof src, "synth");
            else
                std::snprintf(src, sizeof src, "%u", source_frame);
            std::fprintf(
                stderr,
                "[%4.0fs] %5.1f frames/s  %10s/s  transitions %llu (total %llu)  source %-5s  lateness %.1f ms "
                "(max %.1f)\n",
                std::chrono::duration<double>(now - t_begin).count(), double(win_frames) / dt,
                human_bytes(double(win_bytes) / dt).c_str(), (unsigned long long)win_transitions,
                (unsigned long long)transitions, src, last_late, win_late_max);
        }
        win_frames = win_bytes = win_transitions = 0;
        win_late_max = 0;
        win_start = now;
    };

    ResumeOptions ro;
    ro.keep_going = keep_going;
    ro.read_timeout = 10;
    ro.on_reconnect = [&](int attempt, const std::string& why) {
        std::fprintf(stderr, "motex play: stream lost (%s); reconnecting%s (attempt %d)\n", why.c_str(),
                     session ? "" : " with the last cursor", attempt);
        new_connection = true;
    };
    auto resume = [&](const std::string& cursor, uint64_t) -> Url {
        Url u = first;
        if (!session && !cursor.empty()) u.set("cursor", cursor);
        return u;
    };
    ResumingStream rs(first, resume, ro);

    proto::FrameDecoder decoder;
    StreamCallbacks cb;
    cb.on_hello = [&](const proto::Hello& h) {
        ensure_basis(decoder, h, first);   // encoding=weights: the source frames, once per version
        decoder.hello(h);
        ++connections;
        new_connection = true;
        if (!h.texture.empty()) texture = h.texture;
        vertices = h.vertices;
        fps = h.fps;
        if (connections == 1 && !o.quiet) {
            const std::string session = h.session ? ", session " + *h.session : "";
            std::fprintf(stderr, "motex play: %s (version %.12s…, %u vertices, %g fps, seed %s%s) from %s\n",
                         texture.c_str(), h.version.c_str(), vertices, fps, std::to_string(h.seed).c_str(),
                         session.c_str(), first.str().c_str());
        }
    };
    cb.on_frame = [&](const proto::FrameHeader& h, std::span<const uint8_t> draco, size_t msg_bytes) {
        auto now = Clock::now();
        const std::vector<float> pos = decoder.frame(h, draco);
        if (vertices) check_frame_vertices(h, pos.size(), vertices);
        if (new_connection) {
            new_connection = false;
            sched_start = now;
            sched_index = h.index;
        }
        double ideal = double(h.index - sched_index) / (fps > 0 ? fps : 30.0);
        double late = (std::chrono::duration<double>(now - sched_start).count() - ideal) * 1000.0;
        last_late = std::max(0.0, late);
        lateness.push_back(last_late);
        win_late_max = std::max(win_late_max, last_late);
        ++frames;
        ++win_frames;
        win_bytes += msg_bytes;
        bytes += msg_bytes;
        if (h.transition_start()) {
            ++transitions;
            ++win_transitions;
        }
        if (h.synthesized()) ++synthesized;
        source_frame = h.source_frame;
        if (now - win_start >= std::chrono::seconds(1)) print_window(now);
    };
    cb.keep_going = keep_going;

    StreamOutcome out;
    std::string failure;
    try {
        out = rs.run(cb);
    } catch (const HttpError& e) {
        if (frames == 0) throw std::runtime_error(e.what());
        failure = e.what();
    } catch (const ConnectError& e) {
        if (frames == 0) throw;
        failure = e.what();
    }
    auto t_end = Clock::now();
    if (win_frames) print_window(t_end);

    double secs = std::chrono::duration<double>(t_end - t_begin).count();
    std::string why = !failure.empty()  ? "error: " + failure
        : out.how == StreamEnd::Stopped ? (g_interrupted ? "interrupted" : "time limit")
        : out.how == StreamEnd::End     ? "END " + out.end_reason
        : out.how == StreamEnd::Error   ? "ERROR " + out.error_code + ": " + out.error_message
                                        : "dropped";
    std::printf("summary: %s\n", texture.c_str());
    std::printf("  ended:        %s after %.1f s\n", why.c_str(), secs);
    std::printf("  frames:       %llu (%.1f frames/s; %llu synthesized)\n", (unsigned long long)frames,
                secs > 0 ? double(frames) / secs : 0.0, (unsigned long long)synthesized);
    std::printf("  bytes:        %s (%s/s)\n", human_bytes(double(bytes)).c_str(),
                human_bytes(secs > 0 ? double(bytes) / secs : 0).c_str());
    std::printf("  transitions:  %llu\n", (unsigned long long)transitions);
    std::printf("  lateness:     p50 %.1f ms, p95 %.1f ms, p99 %.1f ms, max %.1f ms\n", percentile(lateness, 0.5),
                percentile(lateness, 0.95), percentile(lateness, 0.99),
                lateness.empty() ? 0.0 : *std::max_element(lateness.begin(), lateness.end()));
    std::printf("  reconnects:   %llu (duplicates dropped %llu, frames missing %llu)\n",
                (unsigned long long)rs.reconnects(), (unsigned long long)rs.duplicates_dropped(),
                (unsigned long long)rs.frames_missing());
    if (rs.last_index()) std::printf("  last index:   %llu\n", (unsigned long long)*rs.last_index());
    if (!rs.cursor().empty())
        std::printf("  cursor:       %s (next index %llu)\n", rs.cursor().c_str(),
                    (unsigned long long)rs.cursor_next_index());
    std::fflush(stdout);
    if (!failure.empty()) throw std::runtime_error(failure);
    if (out.how == StreamEnd::Error)
        throw std::runtime_error("the server ended the stream with an error (" + out.error_code +
                                 "): " + out.error_message);
}

}   // namespace

void add_play(CLI::App& app) {
    auto o = std::make_shared<PlayOpts>();
    auto* cmd = add_stream_command(
        app, "play", "Play a live stream from a motexd server and report its timing",
        R"(URL: http://HOST:PORT/v1/textures/ID (plays ID/stream), a .../v1/textures/ID/stream?... URL, or a
session's .../v1/sessions/SID/stream URL. Prints frames/s, bytes/s, transitions, the source frame and
lateness once a second on stderr; Ctrl-C (or --seconds) ends with a summary on stdout.
A dropped stream reconnects with its last cursor and drops frames it already has.)",
        Reads::Stream, *o);
    cmd->add_option("--fps", o->fps, "frames per second (default: the texture's)")->check(CLI::PositiveNumber);
    cmd->add_option("--seconds", o->seconds, "stop after this many seconds (default: until Ctrl-C)")
        ->check(CLI::PositiveNumber);
    add_stream_flags(cmd, *o, "no per-second lines");
    cmd->callback([o] { run_play(*o); });
}

}   // namespace motex::cli
