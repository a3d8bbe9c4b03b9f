// Live streams on pacer threads (server/pacer.h, issue 14): a slow reader ended by the send
// budget while the others keep their indices, many streams on a tiny worker pool, thousands of
// streams at once, and the old worker path behind --pacers 0. Contiguity and completion only:
// lateness is bench_load's (bench/load).
#include <catch2/catch.hpp>

#include <cstdlib>

#include <atomic>
#include <fcntl.h>
#include <fstream>
#include <sys/epoll.h>
#include <sys/resource.h>
#include <thread>

#include "tests/raw_http.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;
using clock_type = std::chrono::steady_clock;

namespace {

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-pacer") {}
};

// The bytes of a chunked body (`complete` false when the last chunk never came).
std::string dechunk(const std::string& body, bool& complete) {
    std::string out;
    size_t p = 0;
    complete = false;
    for (;;) {
        const size_t eol = body.find("\r\n", p);
        if (eol == std::string::npos) return out;
        const size_t size = std::stoul(body.substr(p, eol - p), nullptr, 16);
        if (size == 0) {
            complete = true;
            return out;
        }
        if (eol + 2 + size + 2 > body.size()) return out;
        out.append(body, eol + 2, size);
        p = eol + 2 + size + 2;
    }
}

std::vector<proto::Message> decode(const std::string& stream) {
    proto::StreamDecoder dec;
    dec.feed(stream);
    std::vector<proto::Message> out;
    while (auto m = dec.next()) out.push_back(std::move(*m));
    return out;
}

std::string get_request(const std::string& path) { return "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"; }

int threads_of(pid_t pid) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
    return -1;
}

// A blocking loopback connection to `port`; `rcvbuf` > 0 sets SO_RCVBUF first. -1 on failure.
int connect_to(int port, int rcvbuf = 0) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return -1;
    if (rcvbuf > 0) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

// Everything until the peer closes or `timeout_ms` pass without data.
std::string read_to_end(int fd, int timeout_ms) {
    std::string out;
    char buf[65536];
    for (;;) {
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, timeout_ms) <= 0) return out;
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) return out;
        out.append(buf, size_t(n));
    }
}

template <class F>
bool wait_for(F done, std::chrono::seconds limit) {
    const auto until = clock_type::now() + limit;
    while (!done()) {
        if (clock_type::now() > until) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
}

bool contiguous_from(const std::vector<const proto::Message*>& frames, uint64_t first) {
    for (size_t i = 0; i < frames.size(); ++i)
        if (frames[i]->frame_header().index != first + i) return false;
    return true;
}

}   // namespace

TEST_CASE("pacers: a reader that stops reading gets END limit from the send budget, the others keep their indices") {
    Fixture fx;
    Motexd d(fx.lib, {"--stream-send-budget", "16384", "--write-timeout", "30"});
    // A small receive window (set before connecting), so its unread bytes pile up in motexd's
    // socket: the budget counts them.
    const int slow = connect_to(d.port(), 4096);
    REQUIRE(slow >= 0);
    const std::string req = get_request("/v1/textures/flag/stream?fps=120&seed=1");
    REQUIRE(::send(slow, req.data(), req.size(), MSG_NOSIGNAL) == ssize_t(req.size()));

    constexpr int kOthers = 4;
    std::vector<StreamResult> others(kOthers);
    std::vector<std::thread> readers;
    for (int i = 0; i < kOthers; ++i)
        readers.emplace_back([&, i] {
            auto c = d.client();
            others[size_t(i)] = read_stream(c, "/v1/textures/flag/stream?fps=60&seed=" + std::to_string(10 + i),
                                            [](const StreamResult& s) { return s.frames().size() >= 120; });
        });
    // No timing asserted: the budget fills as fast as the kernel's buffers do.
    CHECK(wait_for([&] { return d.metric("motexd_streams_over_budget_total") >= 1; }, std::chrono::seconds(60)));
    for (auto& t : readers) t.join();
    for (auto& r : others) {
        REQUIRE(r.status == 200);
        CHECK(r.error.empty());
        REQUIRE(r.frames().size() == 120);
        CHECK(contiguous_from(r.frames(), 0));
    }
    CHECK(d.metric("motexd_streams_over_budget_total") == 1);

    // The slow reader reads again: every frame it was sent, contiguous, then CURSOR and END
    // "limit" with the cursor after the last of them, then the end of the body.
    const RawResponse res = parse_raw(read_to_end(slow, 10000));
    ::close(slow);
    REQUIRE(res.status == 200);
    CHECK(res.header("Connection") == "close");
    bool complete = false;
    const std::string body = dechunk(res.body, complete);
    CHECK(complete);
    StreamResult s;
    s.messages = decode(body);
    REQUIRE(s.frames().size() > 1);
    CHECK(contiguous_from(s.frames(), 0));
    const json end = s.end();
    REQUIRE(end.is_object());
    CHECK(end["reason"] == "limit");
    const uint64_t next = end["next_index"];
    CHECK(next == s.frames().size());
    // Resuming from that cursor continues the seed's sequence exactly.
    auto c = d.client();
    auto rest = read_stream(c, "/v1/textures/flag/frames?n=10&cursor=" + end["cursor"].get<std::string>());
    auto whole = read_stream(c, "/v1/textures/flag/frames?n=" + std::to_string(next + 10) + "&seed=1");
    auto got = frame_list(s);
    for (auto& f : frame_list(rest)) got.push_back(f);
    CHECK(got == frame_list(whole));
    CHECK(wait_for([&] { return d.metric("motexd_streams_active") == 0; }, std::chrono::seconds(10)));
}

TEST_CASE("pacers: with --threads 4, 150 live streams run at once and /healthz still answers") {
    Fixture fx;
    Motexd d(fx.lib, {"--threads", "4", "--pacers", "2"});
    constexpr int kStreams = 150;
    std::atomic<bool> checked{false};
    std::vector<StreamResult> results(kStreams);
    std::vector<std::thread> readers;
    for (int i = 0; i < kStreams; ++i)
        readers.emplace_back([&, i] {
            auto c = d.client();
            results[size_t(i)] =
                read_stream(c, "/v1/textures/flag/stream?fps=30&encoding=weights&seed=" + std::to_string(i),
                            [&](const StreamResult& s) { return s.frames().size() >= 15 && checked.load(); });
        });
    const bool all_up =
        wait_for([&] { return d.metric("motexd_streams_active") == kStreams; }, std::chrono::seconds(30));
    CHECK(all_up);
    // Every stream is open and none holds a worker: a plain request still gets one at once.
    auto c = d.client();
    auto health = c.Get("/healthz");
    REQUIRE(health);
    CHECK(health->status == 200);
    // Workers + pacers + motexd's own few (signals, sessions reaper, jobs, the worker pool's
    // monitor; under TSan its own background thread): not one per stream.
    const int threads = threads_of(d.pid());
    INFO("motexd threads: " << threads);
    CHECK(threads > 0);
    CHECK(threads <= 4 + 2 + 9);
    checked = true;
    for (auto& t : readers) t.join();
    for (auto& r : results) {
        REQUIRE(r.status == 200);
        CHECK(r.error.empty());
        CHECK(r.frames().size() >= 15);
        CHECK(contiguous_from(r.frames(), 0));
    }
}

TEST_CASE("pacers: thousands of live streams at once, every stream's indices contiguous and paced") {
    // One epoll client over N raw connections (weights frames: a few dozen bytes each).
    const int n = scaled(5000);
    rlimit rl{};
    ::getrlimit(RLIMIT_NOFILE, &rl);
    if (rl.rlim_cur < rl.rlim_max) {
        rl.rlim_cur = rl.rlim_max;
        ::setrlimit(RLIMIT_NOFILE, &rl);
    }
    // This process's sockets and motexd's (which raises its own limit the same way).
    if (rl.rlim_cur < rlim_t(n + 256))
        skip("RLIMIT_NOFILE " + std::to_string(rl.rlim_cur) + " < " + std::to_string(n + 256));
    Fixture fx;
    Motexd d(fx.lib);
    constexpr size_t kFrames = 15;   // per stream, at 5 fps: about 3 s once all are up
    struct Conn {
        int fd = -1;
        std::string raw;
        bool closed = false;
        bool up = false;   // has its second frame: past the start-up burst
    };
    std::vector<Conn> conns(static_cast<size_t>(n));
    const int ep = ::epoll_create1(0);
    REQUIRE(ep >= 0);
    size_t open = 0;
    for (int i = 0; i < n; ++i) {
        Conn& k = conns[size_t(i)];
        k.fd = connect_to(d.port());
        REQUIRE(k.fd >= 0);
        const std::string req =
            get_request("/v1/textures/flag/stream?fps=5&encoding=weights&seed=" + std::to_string(i));
        REQUIRE(::send(k.fd, req.data(), req.size(), MSG_NOSIGNAL) == ssize_t(req.size()));
        ::fcntl(k.fd, F_SETFL, ::fcntl(k.fd, F_GETFL) | O_NONBLOCK);
        epoll_event ev{};
        ev.events = EPOLLIN;
        ev.data.u64 = uint64_t(i);
        REQUIRE(::epoll_ctl(ep, EPOLL_CTL_ADD, k.fd, &ev) == 0);
        ++open;
    }
    // Each stream is read until it holds kFrames frames (or the server ends it), then closed.
    auto frames_in = [](const std::string& raw) {
        const size_t e = raw.find("\r\n\r\n");
        if (e == std::string::npos) return size_t(0);
        bool complete = false;
        const std::string body = dechunk(raw.substr(e + 4), complete);
        proto::StreamDecoder dec;
        dec.feed(body);
        size_t frames = 0;
        while (auto m = dec.next()) frames += m->is(proto::MsgType::Frame) ? 1 : 0;
        return frames;
    };
    // Pacing is judged on the frames written once every stream is up (all N connected, each
    // with 2 frames): the start-up burst of N requests on the workers is not pacing.
    struct Lateness {
        double within_33ms, within_250ms, all;
    };
    auto lateness = [&] {   // from one /metrics answer
        auto c = d.client();
        auto r = c.Get("/metrics");
        REQUIRE(r);
        auto value = [&](const std::string& name) {
            const size_t p = r->body.find("\n" + name + " ");
            REQUIRE(p != std::string::npos);
            return std::stod(r->body.substr(p + name.size() + 2));
        };
        return Lateness{value("motexd_stream_frame_lateness_seconds_bucket{le=\"0.033\"}"),
                        value("motexd_stream_frame_lateness_seconds_bucket{le=\"0.25\"}"),
                        value("motexd_stream_frame_lateness_seconds_count")};
    };
    Lateness at_up{-1, -1, -1};
    size_t up = 0;
    std::vector<epoll_event> events(1024);
    const auto give_up = clock_type::now() + std::chrono::seconds(120);
    while (open > 0 && clock_type::now() < give_up) {
        const int got = ::epoll_wait(ep, events.data(), int(events.size()), 500);
        for (int j = 0; j < got; ++j) {
            Conn& k = conns[events[size_t(j)].data.u64];
            char buf[16384];
            ssize_t r;
            while ((r = ::recv(k.fd, buf, sizeof buf, 0)) > 0) k.raw.append(buf, size_t(r));
            // Decoding from the start each time is quadratic but the bodies are ~1 KB.
            const bool eof = r == 0 || (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
            const size_t frames = frames_in(k.raw);
            if (!k.up && frames >= 2) {
                k.up = true;
                if (++up == size_t(n)) at_up = lateness();
            }
            if (eof || frames >= kFrames) {
                ::epoll_ctl(ep, EPOLL_CTL_DEL, k.fd, nullptr);
                ::close(k.fd);
                k.closed = true;
                --open;
            }
        }
    }
    ::close(ep);
    CHECK(open == 0);
    size_t good = 0;
    std::string first_problem;
    for (int i = 0; i < n; ++i) {
        Conn& k = conns[size_t(i)];
        if (!k.closed) ::close(k.fd);
        const RawResponse res = parse_raw(k.raw);
        bool complete = false;
        StreamResult s;
        s.status = res.status;
        if (res.status == 200) s.messages = decode(dechunk(res.body, complete));
        if (res.status == 200 && s.frames().size() >= kFrames && contiguous_from(s.frames(), 0))
            ++good;
        else if (first_problem.empty())
            first_problem = "stream " + std::to_string(i) + ": status " + std::to_string(res.status) + ", " +
                std::to_string(s.frames().size()) + " frames";
    }
    INFO(first_problem);
    CHECK(good == size_t(n));
    // Pacing: how late the frames written after every stream was up left, against their due
    // time, from motexd's lateness histogram. The target (p99 < 33 ms, one frame at 30 fps) is
    // measured by bench_load on a quiet machine (BENCHMARKS.md); here, beside other tests, 90 %
    // within 33 ms and 99 % within 250 ms (a pacer that bursts or oversleeps fails both). A
    // sanitizer build (MOTEX_TEST_SCALE < 1, several times slower) only reports them.
    REQUIRE(at_up.all >= 0);
    const Lateness end = lateness();
    const double w33 = end.within_33ms - at_up.within_33ms, w250 = end.within_250ms - at_up.within_250ms,
                 all = end.all - at_up.all;
    REQUIRE(all > 0);
    INFO("frames once all streams were up: " << all << ", within 33 ms " << w33 << ", within 250 ms " << w250);
    if (std::getenv("MOTEX_TEST_SCALE") == nullptr) {
        CHECK(w33 >= 0.9 * all);
        CHECK(w250 >= 0.99 * all);
    } else {
        WARN("frames once all streams were up: " << all << ", within 33 ms " << w33 << ", within 250 ms " << w250);
    }
    CHECK(wait_for([&] { return d.metric("motexd_streams_active") == 0; }, std::chrono::seconds(20)));
}

TEST_CASE("pacers: --pacers 0 keeps every live stream on its worker thread") {
    Fixture fx;
    Motexd d(fx.lib, {"--pacers", "0"});
    auto c = d.client();
    auto r = read_stream(c, "/v1/textures/flag/stream?seed=4&fps=60",
                         [](const StreamResult& s) { return s.frames().size() >= 30; });
    REQUIRE(r.status == 200);
    REQUIRE(r.frames().size() == 30);
    CHECK(contiguous_from(r.frames(), 0));
    CHECK(frame_list(r) == frame_list(read_stream(c, "/v1/textures/flag/frames?n=30&seed=4")));
    CHECK(d.metric("motexd_pacer_streams{pacer=\"0\"}") == -1);   // no pacer series
    // SIGTERM still ends a worker's stream with END shutdown.
    CHECK(wait_for([&] { return d.metric("motexd_streams_active") == 0; }, std::chrono::seconds(10)));
    StreamResult live;
    std::atomic<bool> playing{false};
    std::thread reader([&] {
        auto cc = d.client();
        live = read_stream(cc, "/v1/textures/flag/stream?fps=30&seed=3", [&](const StreamResult& s) {
            if (!s.frames().empty()) playing = true;
            return false;
        });
    });
    CHECK(wait_for([&] { return playing.load(); }, std::chrono::seconds(10)));
    CHECK(d.stop() == 0);
    reader.join();
    INFO("status " << live.status << ", " << live.raw.size() << " bytes, " << live.error);
    CHECK(live.end()["reason"] == "shutdown");
    CHECK(live.end()["next_index"] == live.frames().size());
}

TEST_CASE("pacers: a session's stream takes a transition posted while it plays and is logged at its end") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto tex = MotionTexture::open((fx.lib / "flag.mtex").string());
    auto created = c.Post("/v1/sessions", R"({"texture":"flag","seed":5})", "application/json");
    REQUIRE(created);
    REQUIRE(created->status == 201);
    const std::string sid = json::parse(created->body)["session"];
    uint32_t target = 0;
    for (uint32_t f = 0; f < tex->frame_count(); ++f)
        if (tex->playable(f)) target = f;
    std::atomic<bool> playing{false}, posted{false};
    StreamResult live;
    std::thread reader([&] {
        auto cc = d.client();
        live = read_stream(cc, "/v1/sessions/" + sid + "/stream?fps=60", [&](const StreamResult& s) {
            if (s.frames().size() >= 10) playing = true;
            if (!posted || s.frames().empty()) return s.frames().size() >= 2000;
            const auto h = s.frames().back()->frame_header();
            return (h.on_demand() && h.source_frame == target) || s.frames().size() >= 2000;
        });
    });
    CHECK(wait_for([&] { return playing.load(); }, std::chrono::seconds(10)));
    auto tr = c.Post("/v1/sessions/" + sid + "/transition", json{{"to", target}}.dump(), "application/json");
    REQUIRE(tr);
    CHECK(tr->status == 202);
    posted = true;
    reader.join();
    REQUIRE(live.status == 200);
    CHECK(contiguous_from(live.frames(), 0));
    bool reached = false;
    for (auto* m : live.frames()) {
        const auto h = m->frame_header();
        reached |= h.on_demand() && h.source_frame == target;
    }
    CHECK(reached);
    CHECK(live.frames().size() < 2000);

    // The pacer notices the hang-up, frees the session and writes the request's log line with
    // its bytes and its whole life, and its duration metric.
    CHECK(wait_for([&] { return d.metric("motexd_streams_active") == 0; }, std::chrono::seconds(10)));
    CHECK(json_of(c.Get(("/v1/sessions/" + sid).c_str()))["streaming"] == false);
    CHECK(d.metric("motexd_http_request_duration_seconds_count{method=\"GET\",route=\"/v1/sessions/{id}/"
                   "stream\",status_class=\"2xx\"}") == 1);
    const std::string log = d.log();
    const std::string key = " GET /v1/sessions/" + sid + "/stream 200 ";
    const size_t at = log.find(key);
    REQUIRE(at != std::string::npos);
    const size_t eol = log.find('\n', at);
    std::istringstream fields(log.substr(at + key.size(), eol - at - key.size()));   // "12345b 678.9ms"
    uint64_t bytes = 0;
    double ms = 0;
    char unit = 0;
    fields >> bytes >> unit >> ms;
    CHECK(bytes > 10 * 36);         // HELLO and at least ten frames
    CHECK(ms >= 9.0 / 60 * 1000);   // it lasted at least its ten frames' schedule
}
