// frames?n=N bodies written by the pacers (server/pacer_body.h, issue 14): a body in progress
// holds no worker, a keep-alive connection goes on after it, a pipelined request is still
// answered, and the writer gate still bounds bodies and passes a stalled one's slot on.
// Real motexd, raw loopback sockets.
#include <catch2/catch.hpp>

#include <memory>
#include <thread>
#include <vector>

#include "proto/stream.h"
#include "tests/raw_http.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;

namespace {

std::string get(const std::string& target) { return "GET " + target + " HTTP/1.1\r\nHost: x\r\n\r\n"; }

// One whole response (head + Content-Length bytes) from a keep-alive connection; `rest` keeps
// what arrived after it (a pipelined answer).
RawResponse read_response(RawConn& c, std::string& rest, int timeout_ms = 20000) {
    std::string raw = std::move(rest);
    rest.clear();
    char buf[65536];
    for (;;) {
        const auto e = raw.find("\r\n\r\n");
        if (e != std::string::npos) {
            RawResponse r = parse_raw(raw.substr(0, e + 4));
            const size_t length = std::stoul("0" + r.header("Content-Length"));
            if (raw.size() >= e + 4 + length) {
                r.body = raw.substr(e + 4, length);
                rest = raw.substr(e + 4 + length);
                return r;
            }
        }
        if (!c.readable(timeout_ms)) return parse_raw(raw);
        const ssize_t n = ::recv(c.fd(), buf, sizeof buf, 0);
        if (n <= 0) return parse_raw(raw);
        raw.append(buf, size_t(n));
    }
}

// The messages of a whole stream body; its last is END `complete`.
std::vector<proto::Message> decode_all(const std::string& body) {
    proto::StreamDecoder dec;
    dec.feed(body.data(), body.size());
    std::vector<proto::Message> out;
    while (auto m = dec.next()) out.push_back(std::move(*m));
    return out;
}

void check_complete(const RawResponse& r, uint64_t frames) {
    REQUIRE(r.status == 200);
    REQUIRE(r.body.size() == std::stoul(r.header("Content-Length")));
    const auto msgs = decode_all(r.body);
    REQUIRE(!msgs.empty());
    uint64_t n = 0;
    for (const auto& m : msgs) n += m.is(proto::MsgType::Frame);
    CHECK(n == frames);
    REQUIRE(msgs.back().is(proto::MsgType::End));
    CHECK(nlohmann::json::parse(msgs.back().text())["reason"] == "complete");
}

double pacer_bodies(const Motexd& d) {
    return d.metric("motexd_pacer_bodies{pacer=\"0\"}") + d.metric("motexd_pacer_bodies{pacer=\"1\"}");
}

}   // namespace

TEST_CASE("bodies: readers that stop reading hold no worker, and each then gets its whole body") {
    ServerLibrary lib("server-bodies-stall");
    Motexd d(lib.lib, {"--threads", "4", "--pacers", "2", "--write-timeout", "60"});
    constexpr int kReaders = 16;
    constexpr int kFrames = 3000;   // ~8 MB of draco: far more than the socket buffers hold
    std::vector<std::unique_ptr<RawConn>> readers;
    for (int i = 0; i < kReaders; ++i) {
        readers.push_back(std::make_unique<RawConn>(d.port(), 4096));
        REQUIRE(readers.back()->send(
            get("/v1/textures/flag/frames?n=" + std::to_string(kFrames) + "&seed=" + std::to_string(i + 1))));
    }
    // Every body is on a pacer (none on one of the 4 workers), and the workers answer at once.
    double on_pacers = 0;
    for (int i = 0; i < 100 && on_pacers < kReaders; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        on_pacers = pacer_bodies(d);
    }
    CHECK(on_pacers == kReaders);
    auto c = d.client();
    for (int i = 0; i < 3; ++i) {
        auto r = c.Get("/v1/textures/flag/frames?n=30&seed=99");
        REQUIRE(r);
        CHECK(r->status == 200);
    }
    for (auto& reader : readers) {
        std::string rest;
        check_complete(read_response(*reader, rest), kFrames);
    }
    CHECK(pacer_bodies(d) == 0);
}

TEST_CASE("bodies: with many connections open, bodies under a small unsent bound (--body-lowat-kb) all arrive whole") {
    // 48 connections (over the 32 from which the bound applies), each body ~800 KB against a
    // 16 KiB bound, read only after a second, one reader after another: every body goes out in
    // many EPOLLOUT turns of the pacers. Every seed twice: the second body is the response
    // cache's capture, and must be the same bytes.
    ServerLibrary lib("server-bodies-lowat");
    Motexd d(lib.lib, {"--threads", "4", "--pacers", "2", "--body-lowat-kb", "16", "--write-timeout", "60"});
    constexpr int kReaders = 48;
    constexpr int kFrames = 300;
    std::vector<std::unique_ptr<RawConn>> readers;
    for (int i = 0; i < kReaders; ++i) {
        readers.push_back(std::make_unique<RawConn>(d.port(), 4096));
        REQUIRE(readers.back()->send(
            get("/v1/textures/flag/frames?n=" + std::to_string(kFrames) + "&seed=" + std::to_string(1 + i / 2))));
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
    std::vector<std::string> bodies(kReaders);
    for (int i = 0; i < kReaders; ++i) {
        std::string rest;
        const RawResponse r = read_response(*readers[size_t(i)], rest);
        check_complete(r, kFrames);
        bodies[size_t(i)] = r.body;
    }
    for (int i = 0; i + 1 < kReaders; i += 2)
        CHECK(bodies[size_t(i)] == bodies[size_t(i) + 1]);   // same seed, same bytes
    CHECK(pacer_bodies(d) == 0);
}

TEST_CASE("bodies: a keep-alive connection goes on after pacer bodies, computed and cached, to its request limit") {
    ServerLibrary lib("server-bodies-keepalive");
    Motexd d(lib.lib, {"--keep-alive-requests", "5"});
    RawConn conn(d.port());
    REQUIRE(conn.ok());
    const std::string url = "/v1/textures/flag/frames?n=200&seed=5";
    std::string rest, first;
    for (int i = 1; i <= 5; ++i) {
        INFO("request " << i);
        // 1 computed, 2 computed and captured, 3 cached, 4 /healthz, 5 the limit: then closed.
        REQUIRE(conn.send(get(i == 4 ? std::string("/healthz") : url)));
        RawResponse r = read_response(conn, rest);
        REQUIRE(r.status == 200);
        CHECK((r.header("Connection") == "close") == (i == 5));
        if (i == 4) continue;
        check_complete(r, 200);
        if (i == 1) first = r.body;
        CHECK(r.body == first);   // byte-identical, cached or not
    }
    CHECK(d.metric("motexd_response_cache_hits_total") >= 1);
    CHECK(conn.read_all(5000).empty());   // closed after the limit
}

TEST_CASE("bodies: requests pipelined behind a frames request are all answered, in order") {
    ServerLibrary lib("server-bodies-pipelined");
    Motexd d(lib.lib);
    RawConn conn(d.port());
    REQUIRE(conn.ok());
    REQUIRE(conn.send(get("/v1/textures/flag/frames?n=100&seed=1") + get("/v1/textures/flag/frames?n=50&seed=2") +
                      get("/healthz")));
    std::string rest;
    check_complete(read_response(conn, rest), 100);
    check_complete(read_response(conn, rest), 50);
    RawResponse h = read_response(conn, rest);
    CHECK(h.status == 200);
    CHECK(h.body.find("ok") != std::string::npos);
}

TEST_CASE("bodies: with one writer slot, a stalled reader's body passes its slot on, and still finishes") {
    ServerLibrary lib("server-bodies-gate");
    // Without the grace rule the second body would wait for the first one's 60 s write timeout.
    Motexd d(lib.lib, {"--max-active-writers", "1", "--write-timeout", "60"});
    RawConn stalled(d.port(), 4096);
    REQUIRE(stalled.send(get("/v1/textures/flag/frames?n=3000&seed=1")));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    RawConn next(d.port());
    REQUIRE(next.send(get("/v1/textures/flag/frames?n=300&seed=2")));
    std::string rest;
    const auto t0 = std::chrono::steady_clock::now();
    check_complete(read_response(next, rest, 20000), 300);
    // Well under the write timeout (generous: sanitizer builds on a loaded machine).
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20));
    std::string rest2;
    check_complete(read_response(stalled, rest2), 3000);
}

TEST_CASE("bodies: with --pacers 0 bodies stay on their workers") {
    ServerLibrary lib("server-bodies-workers");
    Motexd d(lib.lib, {"--pacers", "0"});
    RawConn conn(d.port());
    REQUIRE(conn.send(get("/v1/textures/flag/frames?n=100&seed=1") + get("/v1/textures/flag/frames?n=100&seed=1")));
    std::string rest;
    const RawResponse a = read_response(conn, rest);
    check_complete(a, 100);
    const RawResponse b = read_response(conn, rest);
    CHECK(b.body == a.body);
}

TEST_CASE(
    "bodies: with no room for recordings (--recorded-bodies-bytes) bodies are played twice, byte for byte the same") {
    ServerLibrary lib("server-bodies-budget");
    Motexd recorded(lib.lib, {"--response-cache-bytes", "0"});
    Motexd played(lib.lib, {"--response-cache-bytes", "0", "--recorded-bodies-bytes", "0"});
    // Up to 4,096 frames a body is recorded when there is room; 5,000 is always played twice.
    for (const char* q : {"n=1&seed=3", "n=300&seed=4", "n=300&seed=4&encoding=delta", "n=300&seed=5&encoding=weights",
                          "n=4096&seed=6", "n=5000&seed=7"}) {
        INFO(q);
        const std::string target = std::string("/v1/textures/flag/frames?") + q;
        RawConn a(recorded.port()), b(played.port());
        REQUIRE(a.send(get(target)));
        REQUIRE(b.send(get(target)));
        std::string rest_a, rest_b;
        const RawResponse ra = read_response(a, rest_a), rb = read_response(b, rest_b);
        REQUIRE(ra.status == 200);
        REQUIRE(rb.status == 200);
        CHECK(ra.header("X-Motex-Cursor") == rb.header("X-Motex-Cursor"));
        CHECK(ra.header("Content-Length") == rb.header("Content-Length"));
        CHECK(ra.body == rb.body);
    }
    // The two paths were taken: n=5000 is always played twice; with no room, every body is.
    CHECK(recorded.metric("motexd_frames_bodies_total{pass=\"recorded\"}") == 5);
    CHECK(recorded.metric("motexd_frames_bodies_total{pass=\"played_twice\"}") == 1);
    CHECK(played.metric("motexd_frames_bodies_total{pass=\"recorded\"}") == 0);
    CHECK(played.metric("motexd_frames_bodies_total{pass=\"played_twice\"}") == 6);
}

TEST_CASE("bodies: on SIGTERM a body under way is finished, then its connection closes and motexd exits") {
    ServerLibrary lib("server-bodies-sigterm");
    Motexd d(lib.lib, {"--write-timeout", "30"});
    RawConn slow(d.port(), 4096);
    REQUIRE(slow.send(get("/v1/textures/flag/frames?n=3000&seed=4")));
    // Read a little, so the body is under way on its pacer and far from done.
    std::string rest(4096, '\0');
    REQUIRE(slow.readable(10000));
    const ssize_t got = ::recv(slow.fd(), rest.data(), rest.size(), 0);
    REQUIRE(got > 0);
    rest.resize(size_t(got));
    d.signal(SIGTERM);
    const RawResponse r = read_response(slow, rest);
    check_complete(r, 3000);
    CHECK(r.header("Connection") != "close");   // the head went out before the signal...
    CHECK(slow.read_all(10000).empty());        // ...and the connection closes after the body
    CHECK(d.stop() == 0);
}
