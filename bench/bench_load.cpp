// bench_load: many concurrent live streams against one motexd, measuring frame lateness.
//
//   bench_load [--streams N] [--fps F] [--duration S] [--warmup S] [--client-threads T]
//              [--url http://HOST:PORT] [--server-pid PID] [--texture ID] [--sweep [--sweep-list A,B,..]]
//              [--motexd PATH] [--motex PATH] [--source DIR] [--p99-limit MS] [--encoding draco|delta|weights]
//   (CLI11; --help lists them with their defaults)
//
// Without --url it starts its own motexd (next to this binary: ../server/motexd; bench/motexd_process.h) on a loopback
// ephemeral port, over a temp library holding `pdance` (built once from ../shared/data/pdance
// with `motex build`, cached next to this binary) or, when that data is absent, the demo flag.
// Its HTTP thread pool is sized for the streams (every motexd stream holds one thread).
//
// The client is a few threads with non-blocking sockets and epoll (not one thread per stream):
// each stream is a raw HTTP/1.1 GET of /v1/textures/ID/stream?seed=i&fps=F; the chunked body
// is parsed in place and only FRAME message headers are looked at. Lateness of a frame =
// arrival time - (arrival of the stream's first frame + (index - first index) / fps).
// Frames are measured during [warm-up end, warm-up end + duration]; CPU% is over the same
// window (server: utime+stime from /proc/PID/stat; client: getrusage of this process).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <CLI/CLI.hpp>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/motexd_process.h"
#include "proto/stream.h"

namespace fs = std::filesystem;
namespace proto = motex::proto;
namespace bench = motex::bench;
using Clock = std::chrono::steady_clock;

namespace {

int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

[[noreturn]] void die(const std::string& msg) { bench::die("bench_load", msg); }

// ---- options ------------------------------------------------------------------------------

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
};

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
    if (o.streams < 1 || o.fps <= 0 || o.duration <= 0 || o.warmup < 0 || o.client_threads < 1 || o.sweep_list.empty())
        die("bad option values");
    std::sort(o.sweep_list.begin(), o.sweep_list.end());
    return o;
}

// ---- the server ---------------------------------------------------------------------------

using bench::self_dir;

struct Server {
    std::string host = "127.0.0.1";
    int port = 0;
    pid_t pid = 0;   // CPU is sampled from this process (0: unknown)
    bool owned = false;
    fs::path dir;
    bench::MotexdProcess process;

    ~Server() { stop(); }
    void stop() {
        if (!owned) return;
        process.stop();
        pid = 0;
        std::error_code ec;
        if (!dir.empty()) fs::remove_all(dir, ec);
    }
};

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
        auto src = find_pdance(o);
        if (src) {
            fs::path cache = self_dir() / "bench_load_pdance.mtex";
            fs::path motex = o.motex.empty() ? self_dir() / ".." / "cli" / "motex" : fs::path(o.motex);
            // Rebuilt when motex is newer than the cache: a new build may add sections (delta frames).
            if (!fs::exists(cache) || (fs::exists(motex) && fs::last_write_time(cache) < fs::last_write_time(motex))) {
                if (!fs::exists(motex)) die("motex not found at " + motex.string() + " (pass --motex)");
                std::fprintf(stderr, "bench_load: building pdance.mtex from %s (once; cached at %s)\n", src->c_str(),
                             cache.c_str());
                std::string tmp = cache.string() + ".tmp.mtex";
                if (bench::run_wait("bench_load", {motex.string(), "build", src->string(), "-o", tmp, "-q"},
                                    (s.dir / "build.log").string()) != 0)
                    die("motex build failed; see " + (s.dir / "build.log").string());
                fs::rename(tmp, cache);
            }
            fs::copy_file(cache, lib / "pdance.mtex");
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
    int threads = max_streams + 100;
    std::vector<std::string> args = {bin.string(),
                                     "--library",
                                     lib.string(),
                                     "--host",
                                     "127.0.0.1",
                                     "--port",
                                     "0",
                                     "--port-file",
                                     (s.dir / "port").string(),
                                     "--threads",
                                     std::to_string(threads),
                                     "--max-streams",
                                     std::to_string(max_streams + 16),
                                     "--write-timeout",
                                     "10"};
    if (demo) args.push_back("--demo");
    std::string log = (s.dir / "motexd.log").string();
    s.process.start("bench_load", args, s.dir / "port", log);
    s.owned = true;
    s.pid = s.process.pid;
    s.port = s.process.port;
    std::fprintf(stderr, "bench_load: started motexd pid %d on 127.0.0.1:%d (%d threads, log %s)\n", int(s.pid), s.port,
                 threads, log.c_str());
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

bool wait_ready(const Server& s, double seconds) {
    auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < end) {
        httplib::Client c(s.host, s.port);
        c.set_connection_timeout(1, 0);
        auto r = c.Get("/readyz");
        if (r && r->status == 200) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
}

// utime + stime in seconds, or -1.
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

double self_cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    auto tv = [](const timeval& t) { return double(t.tv_sec) + double(t.tv_usec) / 1e6; };
    return tv(u.ru_utime) + tv(u.ru_stime);
}

// ---- the client ---------------------------------------------------------------------------

struct Window {
    std::atomic<int64_t> begin{INT64_MAX}, end{INT64_MAX};
    std::atomic<bool> stop{false};
};

struct Conn {
    int fd = -1;
    int id = 0;
    enum State : uint8_t { Connecting, Head, ChunkSize, ChunkData, ChunkCrlf, Closed } state = Connecting;
    bool failed = false;
    std::string head;   // response head, then the chunk-size line
    uint64_t chunk_left = 0;
    int chunk_crlf_left = 0;
    // stream parser
    uint8_t hdr[16];
    uint32_t hdr_len = 0;   // bytes of preamble / message header gathered
    bool preamble = false;
    uint64_t payload_left = 0;
    uint16_t type = 0;
    uint8_t idx[8];
    uint32_t idx_len = 0;
    // schedule
    bool have_first = false;
    int64_t first_ns = 0;
    uint64_t first_index = 0;
    uint64_t frames_in_window = 0;
};

struct ThreadStats {
    std::vector<float> lateness_ms;
    uint64_t frames = 0, bytes = 0;
    int connected = 0, failed = 0, closed_early = 0, http_errors = 0;
    std::string first_error;
};

class Worker {
public:
    Worker(const Options& o, const Server& s, const std::string& texture, int first_id, int count, Window& w,
           std::atomic<int>& ready)
        : o_(o), srv_(s), texture_(texture), first_id_(first_id), count_(count), w_(w), ready_(ready) {}

    void run() {
        ep_ = epoll_create1(EPOLL_CLOEXEC);
        conns_.resize(size_t(count_));
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_port = htons(uint16_t(srv_.port));
        inet_pton(AF_INET, srv_.host.c_str(), &addr.sin_addr);
        const double rate = o_.connect_rate / double(o_.client_threads);   // per thread
        const int64_t t0 = now_ns();
        int opened = 0;
        bool reported = false;
        std::vector<epoll_event> events(1024);
        std::vector<char> buf(256 * 1024);
        while (!w_.stop.load(std::memory_order_relaxed)) {
            // Open connections at the configured rate.
            int64_t due = std::min<int64_t>(count_, int64_t(double(now_ns() - t0) / 1e9 * rate) + 1);
            while (opened < due) open_conn(opened++, addr);
            if (!reported && opened == count_) {
                reported = true;
                ready_.fetch_add(1);
            }
            int n = epoll_wait(ep_, events.data(), int(events.size()), opened < count_ ? 2 : 50);
            int64_t t = now_ns();
            for (int i = 0; i < n; ++i) {
                Conn& c = conns_[events[i].data.u32];
                if (c.state == Conn::Connecting)
                    on_connected(c, events[i].events);
                else
                    on_readable(c, buf, t);
            }
        }
        for (auto& c : conns_)
            if (c.fd >= 0) close(c.fd);
        close(ep_);
    }

    ThreadStats stats;

private:
    void open_conn(int i, const sockaddr_in& addr) {
        Conn& c = conns_[size_t(i)];
        c.id = first_id_ + i;
        c.fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
        if (c.fd < 0) return fail(c, std::string("socket: ") + std::strerror(errno));
        int one = 1;
        setsockopt(c.fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        int rc = connect(c.fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
        if (rc < 0 && errno != EINPROGRESS) return fail(c, std::string("connect: ") + std::strerror(errno));
        epoll_event ev{};
        ev.events = EPOLLOUT;
        ev.data.u32 = uint32_t(i);
        epoll_ctl(ep_, EPOLL_CTL_ADD, c.fd, &ev);
    }

    void fail(Conn& c, const std::string& why) {
        if (c.state == Conn::Closed) return;
        if (!c.have_first)
            ++stats.failed;
        else
            ++stats.closed_early;
        if (stats.first_error.empty()) stats.first_error = "stream " + std::to_string(c.id) + ": " + why;
        c.state = Conn::Closed;
        if (c.fd >= 0) {
            epoll_ctl(ep_, EPOLL_CTL_DEL, c.fd, nullptr);
            close(c.fd);
            c.fd = -1;
        }
    }

    void on_connected(Conn& c, uint32_t events) {
        int err = 0;
        socklen_t len = sizeof err;
        getsockopt(c.fd, SOL_SOCKET, SO_ERROR, &err, &len);
        if (err || (events & EPOLLERR))
            return fail(c, std::string("connect: ") + std::strerror(err ? err : ECONNREFUSED));
        char fps[32];
        std::snprintf(fps, sizeof fps, "%g", o_.fps);
        std::string req = "GET /v1/textures/" + texture_ + "/stream?seed=" + std::to_string(c.id + 1) + "&fps=" + fps +
            "&encoding=" + o_.encoding + " HTTP/1.1\r\nHost: " + srv_.host + ":" + std::to_string(srv_.port) +
            "\r\nAccept: application/vnd.motex.stream\r\nConnection: close\r\n\r\n";
        ssize_t w = send(c.fd, req.data(), req.size(), MSG_NOSIGNAL);
        if (w != ssize_t(req.size())) return fail(c, "short send of the request");
        c.state = Conn::Head;
        ++stats.connected;
        epoll_event ev{};
        ev.events = EPOLLIN | EPOLLRDHUP;
        ev.data.u32 = uint32_t(&c - conns_.data());
        epoll_ctl(ep_, EPOLL_CTL_MOD, c.fd, &ev);
    }

    void on_readable(Conn& c, std::vector<char>& buf, int64_t t) {
        if (c.state == Conn::Closed) return;
        ssize_t r = recv(c.fd, buf.data(), buf.size(), 0);
        if (r == 0) return fail(c, "connection closed by the server");
        if (r < 0) {
            if (errno == EAGAIN || errno == EINTR) return;
            return fail(c, std::string("recv: ") + std::strerror(errno));
        }
        const bool in_window =
            t >= w_.begin.load(std::memory_order_relaxed) && t < w_.end.load(std::memory_order_relaxed);
        if (in_window) stats.bytes += uint64_t(r);
        const char* p = buf.data();
        const char* e = p + r;
        while (p < e && c.state != Conn::Closed) {
            switch (c.state) {
                case Conn::Head: {
                    size_t take = size_t(e - p);
                    size_t old = c.head.size();
                    c.head.append(p, take);
                    auto end = c.head.find("\r\n\r\n");
                    if (end == std::string::npos) {
                        if (c.head.size() > 16384) return fail(c, "response head over 16 KiB");
                        p = e;
                        break;
                    }
                    p += (end + 4) - old;
                    std::string head = c.head.substr(0, end);
                    c.head.clear();
                    int status = 0;
                    std::sscanf(head.c_str(), "HTTP/1.%*d %d", &status);
                    if (status != 200) {
                        ++stats.http_errors;
                        std::string body(p, size_t(e - p));
                        return fail(c, "HTTP " + std::to_string(status) + " " + body.substr(0, 200));
                    }
                    std::string lower = head;
                    std::transform(lower.begin(), lower.end(), lower.begin(),
                                   [](unsigned char ch) { return std::tolower(ch); });
                    if (lower.find("transfer-encoding: chunked") == std::string::npos)
                        return fail(c, "the response is not chunked");
                    c.state = Conn::ChunkSize;
                    break;
                }
                case Conn::ChunkSize: {
                    const char* nl = static_cast<const char*>(std::memchr(p, '\n', size_t(e - p)));
                    if (!nl) {
                        c.head.append(p, size_t(e - p));
                        p = e;
                        break;
                    }
                    c.head.append(p, size_t(nl - p));
                    p = nl + 1;
                    uint64_t size = std::strtoull(c.head.c_str(), nullptr, 16);
                    c.head.clear();
                    if (size == 0) return fail(c, "the stream ended");
                    c.chunk_left = size;
                    c.state = Conn::ChunkData;
                    break;
                }
                case Conn::ChunkData: {
                    size_t take = size_t(std::min<uint64_t>(c.chunk_left, uint64_t(e - p)));
                    parse_stream(c, reinterpret_cast<const uint8_t*>(p), take, t, in_window);
                    p += take;
                    c.chunk_left -= take;
                    if (c.chunk_left == 0) {
                        c.state = Conn::ChunkCrlf;
                        c.chunk_crlf_left = 2;
                    }
                    break;
                }
                case Conn::ChunkCrlf: {
                    int take = int(std::min<ptrdiff_t>(c.chunk_crlf_left, e - p));
                    p += take;
                    c.chunk_crlf_left -= take;
                    if (c.chunk_crlf_left == 0) c.state = Conn::ChunkSize;
                    break;
                }
                default: p = e;
            }
        }
    }

    // Walks the motex stream bytes; only FRAME indices are read.
    void parse_stream(Conn& c, const uint8_t* p, size_t n, int64_t t, bool in_window) {
        while (n > 0 && c.state != Conn::Closed) {
            if (!c.preamble) {
                size_t take = std::min<size_t>(n, 8 - c.hdr_len);
                std::memcpy(c.hdr + c.hdr_len, p, take);
                c.hdr_len += uint32_t(take);
                p += take;
                n -= take;
                if (c.hdr_len == 8) {
                    if (std::memcmp(c.hdr, proto::kMagic, 4) != 0) return fail(c, "bad magic");
                    c.preamble = true;
                    c.hdr_len = 0;
                }
                continue;
            }
            if (c.payload_left == 0 && c.hdr_len < 8) {
                size_t take = std::min<size_t>(n, 8 - c.hdr_len);
                std::memcpy(c.hdr + c.hdr_len, p, take);
                c.hdr_len += uint32_t(take);
                p += take;
                n -= take;
                if (c.hdr_len < 8) continue;
                c.payload_left = proto::le::get32(c.hdr);
                c.type = proto::le::get16(c.hdr + 4);
                c.idx_len = 0;
                if (c.payload_left > proto::kMaxPayload) return fail(c, "message over 64 MiB");
                if (c.payload_left == 0) {
                    c.hdr_len = 0;
                    on_message_end(c, t, in_window);
                }
                continue;
            }
            size_t take = size_t(std::min<uint64_t>(n, c.payload_left));
            if (c.type == uint16_t(proto::MsgType::Frame) && c.idx_len < 8) {
                size_t k = std::min<size_t>(take, 8 - c.idx_len);
                std::memcpy(c.idx + c.idx_len, p, k);
                c.idx_len += uint32_t(k);
            }
            p += take;
            n -= take;
            c.payload_left -= take;
            if (c.payload_left == 0) {
                c.hdr_len = 0;
                on_message_end(c, t, in_window);
            }
        }
    }

    void on_message_end(Conn& c, int64_t t, bool in_window) {
        if (c.type == uint16_t(proto::MsgType::End) || c.type == uint16_t(proto::MsgType::Error))
            return fail(c, c.type == uint16_t(proto::MsgType::End) ? "END" : "ERROR message");
        if (c.type != uint16_t(proto::MsgType::Frame) || c.idx_len < 8) return;
        uint64_t index = proto::le::get64(c.idx);
        if (!c.have_first) {
            c.have_first = true;
            c.first_ns = t;
            c.first_index = index;
        }
        if (!in_window) return;
        double ideal_ns = double(index - c.first_index) / o_.fps * 1e9;
        double late_ms = (double(t - c.first_ns) - ideal_ns) / 1e6;
        stats.lateness_ms.push_back(float(std::max(0.0, late_ms)));
        ++stats.frames;
        ++c.frames_in_window;
    }

    const Options& o_;
    const Server& srv_;
    std::string texture_;
    int first_id_, count_;
    Window& w_;
    std::atomic<int>& ready_;
    int ep_ = -1;
    std::vector<Conn> conns_;
};

struct RunResult {
    int streams = 0;
    double fps = 0, duration = 0;
    uint64_t frames = 0, expected = 0, bytes = 0;
    double p50 = 0, p95 = 0, p99 = 0, max = 0;
    double server_cpu = -1, client_cpu = 0;
    int failed = 0, closed_early = 0, http_errors = 0;
    std::string first_error;
};

double pct(std::vector<float>& v, double p) {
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
    std::printf(
        "| streams | fps | duration (s) | frames delivered | frames expected | delivered | MB/s | p50 ms | p95 ms | "
        "p99 ms | max ms | server CPU %% | client CPU %% | failed streams |\n");
    std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
}

void print_row(const RunResult& r) {
    char cpu[32];
    if (r.server_cpu >= 0)
        std::snprintf(cpu, sizeof cpu, "%.0f", r.server_cpu);
    else
        std::snprintf(cpu, sizeof cpu, "n/a");
    std::printf("| %d | %g | %g | %llu | %llu | %.1f%% | %.1f | %.2f | %.2f | %.2f | %.2f | %s | %.0f | %d |\n",
                r.streams, r.fps, r.duration, (unsigned long long)r.frames, (unsigned long long)r.expected,
                r.expected ? 100.0 * double(r.frames) / double(r.expected) : 0.0, double(r.bytes) / r.duration / 1e6,
                r.p50, r.p95, r.p99, r.max, cpu, r.client_cpu, r.failed + r.closed_early);
    std::fflush(stdout);
    if (!r.first_error.empty()) std::fprintf(stderr, "bench_load: first stream error: %s\n", r.first_error.c_str());
}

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

}   // namespace

int main(int argc, char** argv) {
    Options o = parse_args(argc, argv);
    const int max_streams = o.sweep ? o.sweep_list.back() : o.streams;
    raise_nofile(max_streams + 200);   // the motexd we start inherits it too
    signal(SIGPIPE, SIG_IGN);
    bench::kill_child_on_signals();

    Server srv;
    std::string texture = o.texture;
    if (!o.url.empty()) {
        std::string u = o.url;
        if (u.rfind("http://", 0) != 0) die("--url must be http://HOST:PORT");
        u = u.substr(7);
        u = u.substr(0, u.find('/'));
        auto colon = u.rfind(':');
        srv.host = colon == std::string::npos ? u : u.substr(0, colon);
        srv.port = colon == std::string::npos ? 80 : std::stoi(u.substr(colon + 1));
        if (srv.host == "localhost") srv.host = "127.0.0.1";
        srv.pid = o.server_pid;
        if (texture.empty()) texture = "flag";
    } else {
        start_server(srv, o, max_streams, texture);
    }
    if (!wait_ready(srv, 60)) die("motexd at " + srv.host + ":" + std::to_string(srv.port) + " is not ready");

    // Texture facts for the report.
    std::string info;
    {
        httplib::Client c(srv.host, srv.port);
        auto r = c.Get("/v1/textures/" + texture);
        if (!r || r->status != 200) die("texture " + texture + " is not served (" + (r ? r->body : "no answer") + ")");
        auto j = nlohmann::json::parse(r->body, nullptr, false);
        auto fr = c.Get("/v1/textures/" + texture + "/frames?n=30&seed=1&encoding=" + o.encoding);
        if (!fr || fr->status != 200) die("frames with encoding=" + o.encoding + ": " + (fr ? fr->body : "no answer"));
        size_t per_frame = fr->body.size() / 30;
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "texture `%s`: %d frames, %d vertices, encoding=%s, ~%zu bytes per frame message",
                      texture.c_str(), j.value("frames", 0), j.value("vertices", 0), o.encoding.c_str(), per_frame);
        info = buf;
    }
    std::printf("bench_load: %s; motexd %s:%d; %u CPUs; %d client threads (epoll)\n\n", info.c_str(), srv.host.c_str(),
                srv.port, std::thread::hardware_concurrency(), o.client_threads);

    if (!o.sweep) {
        print_header();
        print_row(run_load(o, srv, texture, o.streams));
        return 0;
    }

    print_header();
    int best = 0;
    for (int n : o.sweep_list) {
        if (srv.owned || srv.port) {
            for (int i = 0; i < 100 && streams_active(srv) > 0; ++i)
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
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
