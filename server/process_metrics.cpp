#include "server/process_metrics.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <unistd.h>
#include <vector>

#ifndef MOTEX_VERSION
#define MOTEX_VERSION "unknown"
#endif
#ifndef MOTEX_COMMIT
#define MOTEX_COMMIT "unknown"
#endif

namespace motex::server {

namespace {

void sample(std::ostream& o, const char* name, const char* type, const char* help, double v) {
    char value[40];
    std::snprintf(value, sizeof value, "%.15g", v);
    o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n' << name << ' ' << value << '\n';
}

// Fields of /proc/self/stat after the command name (which may hold spaces): [0] is field 3, state.
std::vector<std::string> stat_fields() {
    std::ifstream f("/proc/self/stat");
    std::string line;
    std::getline(f, line);
    const size_t close = line.rfind(')');
    if (close == std::string::npos) return {};
    std::istringstream rest(line.substr(close + 1));
    std::vector<std::string> v;
    for (std::string s; rest >> s;) v.push_back(s);
    return v;
}

// Boot time, seconds since the epoch (/proc/stat "btime"), or -1.
double boot_time() {
    std::ifstream f("/proc/stat");
    for (std::string key; f >> key;) {
        if (key == "btime") {
            double t = -1;
            f >> t;
            return t;
        }
        f.ignore(1 << 20, '\n');
    }
    return -1;
}

}   // namespace

void render_process_metrics(std::ostream& o) {
    const double tick = double(::sysconf(_SC_CLK_TCK));
    const double page = double(::sysconf(_SC_PAGESIZE));
    const std::vector<std::string> st = stat_fields();
    // proc(5) numbering: utime 14, stime 15, starttime 22, vsize 23, rss 24; st[i] is field i + 3.
    auto field = [&](size_t n) { return std::stod(st.at(n - 3)); };
    if (st.size() >= 22 && tick > 0) {
        sample(o, "process_cpu_seconds_total", "counter", "Total user and system CPU time spent in seconds.",
               (field(14) + field(15)) / tick);
        sample(o, "process_virtual_memory_bytes", "gauge", "Virtual memory size in bytes.", field(23));
        sample(o, "process_resident_memory_bytes", "gauge", "Resident memory size in bytes.", field(24) * page);
        const double boot = boot_time();
        if (boot >= 0)
            sample(o, "process_start_time_seconds", "gauge", "Start time of the process since unix epoch in seconds.",
                   boot + field(22) / tick);
    }
    std::error_code ec;
    size_t fds = 0;
    for (auto it = std::filesystem::directory_iterator("/proc/self/fd", ec); !ec && it != decltype(it)();
         it.increment(ec))
        ++fds;
    if (!ec) sample(o, "process_open_fds", "gauge", "Number of open file descriptors.", double(fds));
    rlimit lim{};
    if (::getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY)
        sample(o, "process_max_fds", "gauge", "Maximum number of open file descriptors.", double(lim.rlim_cur));
}

void render_build_info(std::ostream& o) {
    o << "# HELP motexd_build_info The motexd build: CMake project version and git commit, value 1.\n"
         "# TYPE motexd_build_info gauge\n"
         "motexd_build_info{version=\"" MOTEX_VERSION "\",commit=\"" MOTEX_COMMIT "\"} 1\n";
}

}   // namespace motex::server
