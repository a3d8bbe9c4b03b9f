// bench_load's command line (CLI11).
#pragma once
#include <string>
#include <vector>

namespace motex::bench {

struct Options {
    int streams = 1000;
    double fps = 30;
    double duration = 20;
    double warmup = 3;
    int client_threads = 2;
    std::string url;   // http://HOST:PORT of a running motexd
    int server_pid = 0;
    std::string texture;   // default: pdance if available, else flag
    bool sweep = false;
    std::vector<int> sweep_list = {250, 500, 1000, 1500, 2000, 2500, 3000, 4000};
    double p99_limit = 33;   // ms, for --sweep
    std::string motexd, motex, source;
    double connect_rate = 2000;       // new connections per second (all threads)
    std::string encoding = "draco";   // FRAME payloads: draco (absolute), delta (key + grid deltas), weights (terms)
    int batch = 1;                    // frames per write (the stream's `batch`; the later ones arrive early)
    int pacers = -1;          // --pacers of the motexd started (-1: its default, one per core; 0: worker threads)
    int server_threads = 0;   // --threads of the motexd started (0: streams + 100, a thread per stream)
};

// Exits (CLI11's status, or 2 for a bad --encoding, 1 for bad values) on a rejected command line.
Options parse_args(int argc, char** argv);

}   // namespace motex::bench
