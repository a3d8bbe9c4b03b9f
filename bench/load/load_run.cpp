#include "bench/load/load_run.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "bench/load/common.h"
#include "bench/markdown_table.h"
#include "bench/load/epoll_client.h"

namespace motex::bench {

static double pct(std::vector<float>& v, double p) {
    if (v.empty()) return 0;
    size_t k = std::min(v.size() - 1, size_t(std::ceil(p * double(v.size())) - 1));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return v[k];
}

RunResult run_load(const Options& o, const Server& s, const std::string& texture, int streams) {
    Window w;
    std::atomic<int> ready{0};
    int threads = std::min(o.client_threads, streams);
    std::vector<std::unique_ptr<Worker>> workers;
    int per = streams / threads, extra = streams % threads, id = 0;
    for (int t = 0; t < threads; ++t) {
        int n = per + (t < extra ? 1 : 0);
        workers.push_back(std::make_unique<Worker>(o, s, texture, id, n, w, ready));
        id += n;
    }
    std::vector<std::thread> th;
    for (auto& wk : workers) th.emplace_back([&wk] { wk->run(); });
    auto t_connect = Clock::now();
    while (ready.load() < threads) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::fprintf(stderr, "bench_load: %d streams opened in %.2f s; warm-up %.0f s, measuring %.0f s\n", streams,
                 std::chrono::duration<double>(Clock::now() - t_connect).count(), o.warmup, o.duration);
    int64_t begin = now_ns() + int64_t(o.warmup * 1e9);
    int64_t end = begin + int64_t(o.duration * 1e9);
    w.begin = begin;
    w.end = end;
    std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(begin)));
    double s0 = proc_cpu_seconds(s.pid), c0 = self_cpu_seconds();
    std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(end)));
    double s1 = proc_cpu_seconds(s.pid), c1 = self_cpu_seconds();
    std::fprintf(stderr, "bench_load: motexd with %d streams open: %lld threads, RSS %.1f MB\n", streams,
                 (long long)proc_status_field(s.pid, "Threads"), double(proc_status_field(s.pid, "VmRSS")) / 1024);
    w.stop = true;
    for (auto& t : th) t.join();

    RunResult r;
    r.streams = streams;
    r.fps = o.fps;
    r.duration = o.duration;
    r.expected = uint64_t(std::llround(double(streams) * o.fps * o.duration));
    std::vector<float> all;
    for (auto& wk : workers) {
        auto& st = wk->stats;
        r.frames += st.frames;
        r.bytes += st.bytes;
        r.failed += st.failed;
        r.closed_early += st.closed_early;
        r.http_errors += st.http_errors;
        if (r.first_error.empty()) r.first_error = st.first_error;
        all.insert(all.end(), st.lateness_ms.begin(), st.lateness_ms.end());
    }
    r.p50 = pct(all, 0.50);
    r.p95 = pct(all, 0.95);
    r.p99 = pct(all, 0.99);
    r.max = all.empty() ? 0 : *std::max_element(all.begin(), all.end());
    if (s0 >= 0 && s1 >= 0) r.server_cpu = (s1 - s0) / o.duration * 100;
    r.client_cpu = (c1 - c0) / o.duration * 100;
    return r;
}

void print_header() {
    print_table_head({"streams", "fps", "duration (s)", "frames delivered", "frames expected", "delivered", "MB/s",
                      "p50 ms", "p95 ms", "p99 ms", "max ms", "server CPU %", "client CPU %", "failed streams"},
                     "rrrrrrrrrrrrrr");
}

void print_row(const RunResult& r) {
    print_table_row({std::to_string(r.streams), cell("%g", r.fps), cell("%g", r.duration), std::to_string(r.frames),
                     std::to_string(r.expected),
                     cell("%.1f%%", r.expected ? 100.0 * double(r.frames) / double(r.expected) : 0.0),
                     cell("%.1f", double(r.bytes) / r.duration / 1e6), cell("%.2f", r.p50), cell("%.2f", r.p95),
                     cell("%.2f", r.p99), cell("%.2f", r.max), r.server_cpu >= 0 ? cell("%.0f", r.server_cpu) : "n/a",
                     cell("%.0f", r.client_cpu), std::to_string(r.failed + r.closed_early)});
    if (!r.first_error.empty()) std::fprintf(stderr, "bench_load: first stream error: %s\n", r.first_error.c_str());
}

}   // namespace motex::bench
