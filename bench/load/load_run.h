// One measured run of bench_load (N streams, warm-up, window) and its markdown report row.
#pragma once
#include <cstdint>
#include <string>

#include "bench/load/options.h"
#include "bench/load/server.h"

namespace motex::bench {

struct RunResult {
    int streams = 0;
    double fps = 0, duration = 0;
    uint64_t frames = 0, expected = 0, bytes = 0;
    double p50 = 0, p95 = 0, p99 = 0, max = 0;
    double server_cpu = -1, client_cpu = 0;   // % of one core over the window (-1: unknown)
    int failed = 0, closed_early = 0, http_errors = 0;
    std::string first_error;
};

// Opens `streams` streams over Options::client_threads workers, waits until all are open, lets
// Options::warmup pass, then measures for Options::duration.
RunResult run_load(const Options& o, const Server& s, const std::string& texture, int streams);

void print_header();
void print_row(const RunResult& r);

}   // namespace motex::bench
