#include "bench/load/server.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <httplib.h>
#include <iterator>
#include <optional>
#include <sstream>
#include <vector>

#include "bench/load/common.h"

namespace motex::bench {

namespace fs = std::filesystem;

[[noreturn]] void die(const std::string& msg) {
    std::fprintf(stderr, "bench_load: %s\n", msg.c_str());
    std::exit(1);
}

fs::path self_dir() {
    std::error_code ec;
    auto p = fs::read_symlink("/proc/self/exe", ec);
    return ec ? fs::current_path() : p.parent_path();
}

void Server::stop() {
    if (!owned) return;
    process.stop(10);   // a drain of thousands of streams may take a few seconds
    pid = 0;
    std::error_code ec;
    if (!dir.empty()) fs::remove_all(dir, ec);
}

namespace {

std::optional<fs::path> find_pdance(const Options& o) {
    std::vector<fs::path> c;
    if (!o.source.empty()) c.push_back(o.source);
    if (const char* env = std::getenv("MOTEX_SHARED_DATA")) c.push_back(fs::path(env) / "pdance");
    c.push_back(self_dir() / ".." / ".." / ".." / "shared" / "data" / "pdance");   // /work/main/build-x/bench
    c.push_back(fs::current_path() / ".." / "shared" / "data" / "pdance");
    c.push_back(fs::current_path() / ".." / ".." / "shared" / "data" / "pdance");
    for (auto& p : c) {
        std::error_code ec;
        if (fs::is_directory(p, ec)) return fs::weakly_canonical(p, ec);
    }
    return std::nullopt;
}

// pdance.mtex, built once with `motex build` and cached next to this binary.
fs::path pdance_mtex(const Options& o, const fs::path& src, const fs::path& work) {
    fs::path cache = self_dir() / "bench_load_pdance.mtex";
    fs::path motex = o.motex.empty() ? self_dir() / ".." / "cli" / "motex" : fs::path(o.motex);
    // Rebuilt when motex is newer than the cache: a new build may add sections (delta frames).
    if (fs::exists(cache) && !(fs::exists(motex) && fs::last_write_time(cache) < fs::last_write_time(motex)))
        return cache;
    if (!fs::exists(motex)) die("motex not found at " + motex.string() + " (pass --motex)");
    std::fprintf(stderr, "bench_load: building pdance.mtex from %s (once; cached at %s)\n", src.c_str(), cache.c_str());
    const std::string tmp = cache.string() + ".tmp.mtex";
    const fs::path log = work / "build.log";
    if (support::run_to_exit({{motex.string(), "build", src.string(), "-o", tmp, "-q"}, log, true, {}}) != 0)
        die("motex build failed; see " + log.string());
    fs::rename(tmp, cache);
    return cache;
}

}   // namespace

void start_server(Server& s, const Options& o, int max_streams, std::string& texture) {
    fs::path bin = o.motexd.empty() ? self_dir() / ".." / "server" / "motexd" : fs::path(o.motexd);
    if (!fs::exists(bin)) die("motexd not found at " + bin.string() + " (build it, or pass --motexd / --url)");
    char tmpl[] = "/tmp/bench_load-XXXXXX";
    if (!mkdtemp(tmpl)) die("mkdtemp failed");
    s.dir = tmpl;
    fs::path lib = s.dir / "library";
    fs::create_directories(lib);
    bool demo = false;
    if (texture.empty() || texture == "pdance") {
        if (auto src = find_pdance(o)) {
            fs::copy_file(pdance_mtex(o, *src, s.dir), lib / "pdance.mtex");
            texture = "pdance";
        } else {
            if (texture == "pdance") die("--texture pdance: ../shared/data/pdance not found (pass --source DIR)");
            std::fprintf(stderr, "bench_load: ../shared/data/pdance not found; using the demo texture flag\n");
            texture = "flag";
            demo = true;
        }
    } else {
        demo = true;   // flag or tree
    }
    // Without pacers every motexd stream holds a pool thread.
    const int threads = o.server_threads > 0 ? o.server_threads : max_streams + 100;
    const fs::path port_file = s.dir / "port";
    support::Spawn spawn{{bin.string(), "--library", lib.string(), "--host", "127.0.0.1", "--port", "0", "--port-file",
                          port_file.string(), "--threads", std::to_string(threads), "--max-streams",
                          std::to_string(max_streams + 16), "--write-timeout", "10"},
                         s.dir / "motexd.log",
                         true,
                         {}};
    if (demo) spawn.argv.push_back("--demo");
    if (o.pacers >= 0) {
        spawn.argv.push_back("--pacers");
        spawn.argv.push_back(std::to_string(o.pacers));
    }
    try {
        s.process.start(spawn, port_file, 60);   // a demo build can take a few seconds
    } catch (const support::ProcessError& e) {
        die(e.what());
    }
    s.owned = true;
    s.pid = s.process.pid();
    s.port = s.process.port();
    std::fprintf(stderr, "bench_load: started motexd pid %d on 127.0.0.1:%d (%d threads, log %s)\n", int(s.pid), s.port,
                 threads, spawn.log.c_str());
}

void connect_server(Server& s, const Options& o) {
    std::string u = o.url;
    if (u.rfind("http://", 0) != 0) die("--url must be http://HOST:PORT");
    u = u.substr(7);
    u = u.substr(0, u.find('/'));
    auto colon = u.rfind(':');
    s.host = colon == std::string::npos ? u : u.substr(0, colon);
    s.port = colon == std::string::npos ? 80 : std::stoi(u.substr(colon + 1));
    if (s.host == "localhost") s.host = "127.0.0.1";
    s.pid = o.server_pid;
}

int64_t streams_active(const Server& s) {
    httplib::Client c(s.host, s.port);
    c.set_connection_timeout(2, 0);
    auto r = c.Get("/metrics");
    if (!r || r->status != 200) return -1;
    std::istringstream in(r->body);
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("motexd_streams_active ", 0) == 0) return std::stoll(line.substr(22));
    return -1;
}

double proc_cpu_seconds(pid_t pid) {
    if (pid <= 0) return -1;
    std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
    std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    auto p = s.rfind(')');
    if (p == std::string::npos) return -1;
    std::istringstream in(s.substr(p + 2));
    std::vector<std::string> fields;
    std::string tok;
    while (in >> tok) fields.push_back(tok);
    if (fields.size() < 13) return -1;   // fields[0] is field 3 (state); utime = 14, stime = 15
    double ticks = double(std::stoull(fields[11]) + std::stoull(fields[12]));
    return ticks / double(sysconf(_SC_CLK_TCK));
}

int64_t proc_status_field(pid_t pid, const std::string& field) {
    if (pid <= 0) return -1;
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind(field + ":", 0) == 0) return std::stoll(line.substr(field.size() + 1));
    return -1;
}

double self_cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    auto tv = [](const timeval& t) { return double(t.tv_sec) + double(t.tv_usec) / 1e6; };
    return tv(u.ru_utime) + tv(u.ru_stime);
}

}   // namespace motex::bench
