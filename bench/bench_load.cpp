// bench_load: many concurrent live streams against one motexd, measuring frame lateness.
//
//   bench_load [--streams N] [--fps F] [--duration S] [--warmup S] [--client-threads T]
//              [--url http://HOST:PORT] [--server-pid PID] [--texture ID] [--sweep [--sweep-list A,B,..]]
//              [--motexd PATH] [--motex PATH] [--source DIR] [--p99-limit MS] [--encoding draco|delta|weights]
//   (CLI11, bench/load/options.cpp; --help lists them with their defaults)
//
// Without --url it starts its own motexd (next to this binary: ../server/motexd) on a loopback
// ephemeral port, over a temp library holding `pdance` (built once from ../shared/data/pdance
// with `motex build`, cached next to this binary) or, when that data is absent, the demo flag
// (bench/load/server.cpp; the process control is tests/support/motexd_process.h, shared with
// the tests). Its HTTP thread pool is sized for the streams (every motexd stream holds one thread).
//
// The client is a few epoll threads (bench/load/epoll_client.h). Frames are measured during
// [warm-up end, warm-up end + duration]; CPU% is over the same window (server: utime+stime from
// /proc/PID/stat; client: getrusage of this process) (bench/load/load_run.h).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "bench/load/common.h"
#include "bench/load/load_run.h"
#include "bench/load/options.h"
#include "bench/load/server.h"

using namespace motex::bench;

namespace {

void raise_nofile(int need) {
    rlimit rl{};
    getrlimit(RLIMIT_NOFILE, &rl);
    rlim_t want = rlim_t(need) * 2 + 1024;
    if (rl.rlim_cur < want) {
        rl.rlim_cur = std::min(rl.rlim_max, std::max(want, rl.rlim_cur));
        setrlimit(RLIMIT_NOFILE, &rl);
        getrlimit(RLIMIT_NOFILE, &rl);
    }
    if (rl.rlim_cur < rlim_t(need) + 64)
        std::fprintf(stderr, "bench_load: warning: RLIMIT_NOFILE is %llu, below the %d streams needed\n",
                     (unsigned long long)rl.rlim_cur, need);
}

// The texture's facts for the report's first line; exits if it is not served in `encoding`.
std::string texture_info(const Server& srv, const std::string& texture, const std::string& encoding) {
    httplib::Client c(srv.host, srv.port);
    auto r = c.Get("/v1/textures/" + texture);
    if (!r || r->status != 200) die("texture " + texture + " is not served (" + (r ? r->body : "no answer") + ")");
    auto j = nlohmann::json::parse(r->body, nullptr, false);
    auto fr = c.Get("/v1/textures/" + texture + "/frames?n=30&seed=1&encoding=" + encoding);
    if (!fr || fr->status != 200) die("frames with encoding=" + encoding + ": " + (fr ? fr->body : "no answer"));
    size_t per_frame = fr->body.size() / 30;
    char buf[256];
    std::snprintf(buf, sizeof buf, "texture `%s`: %d frames, %d vertices, encoding=%s, ~%zu bytes per frame message",
                  texture.c_str(), j.value("frames", 0), j.value("vertices", 0), encoding.c_str(), per_frame);
    return buf;
}

}   // namespace

int main(int argc, char** argv) {
    Options o = parse_args(argc, argv);
    const int max_streams = o.sweep ? o.sweep_list.back() : o.streams;
    raise_nofile(max_streams + 200);   // the motexd we start inherits it too
    signal(SIGPIPE, SIG_IGN);

    Server srv;   // an owned motexd gets SIGTERM if this process dies (PR_SET_PDEATHSIG)
    std::string texture = o.texture;
    if (!o.url.empty()) {
        connect_server(srv, o);
        if (texture.empty()) texture = "flag";
    } else {
        start_server(srv, o, max_streams, texture);
    }
    if (!motex::support::wait_ready(srv.host, srv.port, Clock::now() + std::chrono::seconds(60)))
        die("motexd at " + srv.host + ":" + std::to_string(srv.port) + " is not ready");

    const std::string info = texture_info(srv, texture, o.encoding);
    std::printf("bench_load: %s; motexd %s:%d; %u CPUs; %d client threads (epoll)%s\n\n", info.c_str(),
                srv.host.c_str(), srv.port, std::thread::hardware_concurrency(), o.client_threads,
                o.batch > 1 ? ("; batch=" + std::to_string(o.batch) + " (frames per write)").c_str() : "");

    print_header();
    if (!o.sweep) {
        print_row(run_load(o, srv, texture, o.streams));
        return 0;
    }
    int best = 0;
    for (int n : o.sweep_list) {
        // The previous N's streams end before the next N starts (up to 10 s).
        for (int i = 0; i < 100 && streams_active(srv) > 0; ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        RunResult r = run_load(o, srv, texture, n);
        print_row(r);
        bool ok = r.p99 < o.p99_limit && r.failed + r.closed_early == 0 && r.frames >= r.expected * 95 / 100;
        if (!ok) break;
        best = n;
    }
    std::printf("\nlargest N with p99 lateness < %g ms (all streams up, >= 95%% of frames delivered): %d\n",
                o.p99_limit, best);
    return 0;
}
