// The motexd bench_load measures: its own (started over a temp library with pdance or a demo,
// its thread pool sized for the streams) or one already running (--url). Plus the CPU
// counters the report reads.
#pragma once
#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "bench/load/options.h"
#include "tests/support/motexd_process.h"

namespace motex::bench {

struct Server {
    std::string host = "127.0.0.1";
    int port = 0;
    pid_t pid = 0;   // CPU is sampled from this process (0: unknown)
    bool owned = false;
    std::filesystem::path dir;   // the temp library of an owned motexd
    support::MotexdProcess process;

    ~Server() { stop(); }
    void stop();
};

// Starts motexd (Options::motexd or ../server/motexd) with room for `max_streams`; `texture`
// in: the requested id (empty: pdance if its source is found, else flag), out: the one served.
void start_server(Server& s, const Options& o, int max_streams, std::string& texture);

// Points `s` at Options::url (http://HOST:PORT) and --server-pid.
void connect_server(Server& s, const Options& o);

// motexd_streams_active from /metrics, or -1.
int64_t streams_active(const Server& s);

// utime + stime of a process in seconds (from /proc/PID/stat), or -1.
double proc_cpu_seconds(pid_t pid);
// A number field of /proc/PID/status (Threads, VmRSS in kB), or -1.
int64_t proc_status_field(pid_t pid, const std::string& field);
// Of this process (getrusage).
double self_cpu_seconds();

}   // namespace motex::bench
