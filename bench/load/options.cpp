#include "bench/load/options.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "bench/load/common.h"

namespace motex::bench {

// Every option keeps its name and meaning of the hand-written parser this replaced
// (BENCHMARKS.md and bench/*.sh call them).
Options parse_args(int argc, char** argv) {
    Options o;
    CLI::App app{
        "Opens N concurrent live streams at F fps against motexd and prints a markdown table of\n"
        "delivered frames, lateness percentiles and CPU. --sweep runs increasing N and reports the\n"
        "largest with p99 lateness under --p99-limit (default 33 ms).",
        "bench_load"};
    app.add_option("-n,--streams", o.streams, "concurrent streams")->capture_default_str();
    app.add_option("--fps", o.fps, "frames per second of each stream")->capture_default_str();
    app.add_option("--duration", o.duration, "measured seconds (per N with --sweep)")->capture_default_str();
    app.add_option("--warmup", o.warmup, "seconds before measuring")->capture_default_str();
    app.add_option("--client-threads", o.client_threads, "epoll client threads")->capture_default_str();
    app.add_option("--url", o.url, "http://HOST:PORT of a running motexd (default: start one)");
    app.add_option("--server-pid", o.server_pid, "pid of that motexd, for its CPU%");
    app.add_option("--texture", o.texture, "texture id (default: pdance if available, else flag)");
    app.add_flag("--sweep", o.sweep, "run increasing N, report the largest within --p99-limit");
    std::vector<int> sweep_list;
    auto* list =
        app.add_option("--sweep-list", sweep_list, "N values of the sweep, e.g. 250,500,1000 (implies --sweep)")
            ->delimiter(',');
    app.add_option("--p99-limit", o.p99_limit, "ms of p99 lateness for --sweep")->capture_default_str();
    app.add_option("--motexd", o.motexd, "motexd binary (default: ../server/motexd next to this one)");
    app.add_option("--motex", o.motex, "motex binary, to build pdance.mtex (default: ../cli/motex)");
    app.add_option("--source", o.source, "the pdance animation folder (default: ../shared/data/pdance)");
    app.add_option("--connect-rate", o.connect_rate, "new connections per second (all threads)")->capture_default_str();
    app.add_option("--encoding", o.encoding, "FRAME payloads: draco, delta or weights")->capture_default_str();
    app.add_option("--batch", o.batch,
                   "frames per write (the streams' batch=K: motexd sends K frames when the first is due, the "
                   "others early; lateness counts only frames that arrive after their time)")
        ->capture_default_str();
    app.add_option("--pacers", o.pacers, "motexd --pacers (-1: its default; 0: every stream on a worker thread)")
        ->capture_default_str();
    app.add_option("--server-threads", o.server_threads, "motexd --threads (0: streams + 100)")->capture_default_str();
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        std::exit(app.exit(e));
    }
    if (list->count()) {
        o.sweep = true;
        o.sweep_list = sweep_list;
    }
    if (o.encoding != "draco" && o.encoding != "delta" && o.encoding != "weights") {
        std::fprintf(stderr, "bench_load: --encoding must be draco, delta or weights\n");
        std::exit(2);
    }
    if (o.batch < 1 || o.batch > 8) die("--batch must be 1..8");
    if (o.streams < 1 || o.fps <= 0 || o.duration <= 0 || o.warmup < 0 || o.client_threads < 1 || o.sweep_list.empty())
        die("bad option values");
    std::sort(o.sweep_list.begin(), o.sweep_list.end());
    return o;
}

}   // namespace motex::bench
