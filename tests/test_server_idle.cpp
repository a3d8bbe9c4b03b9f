// Idle connections wait in the parker (server/idle_parker.h), not on a worker thread (issue 14):
// hundreds of idle connections beside a 4-thread pool stay open and usable, the keep-alive
// request limit and the idle timeout still hold across parks. Real motexd, raw sockets.
#include <catch2/catch.hpp>

#include <memory>
#include <vector>

#include "tests/raw_http.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;

namespace {

const std::string kHealth = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";

// One answer on a keep-alive connection (the /healthz body is small: one read of its bytes).
RawResponse one_answer(RawConn& c, int timeout_ms = 10000) {
    std::string raw;
    char buf[4096];
    while (c.readable(timeout_ms)) {
        ssize_t n = ::recv(c.fd(), buf, sizeof buf, 0);
        if (n <= 0) break;
        raw.append(buf, size_t(n));
        auto r = parse_raw(raw);
        if (r.status && r.body.size() >= size_t(std::stoul("0" + r.header("Content-Length")))) return r;
    }
    return parse_raw(raw);
}

double metric(Motexd& d, const std::string& name) {
    auto c = d.client();
    auto r = c.Get("/metrics");
    REQUIRE(r);
    auto p = r->body.find("\n" + name + " ");
    if (p == std::string::npos) return -1;
    return std::stod(r->body.substr(p + name.size() + 2));
}

template <class F>
bool wait_for(F done, std::chrono::seconds limit) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (!done()) {
        if (std::chrono::steady_clock::now() > until) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
}

}   // namespace

TEST_CASE("idle: 300 idle connections beside 4 workers stay open, and each still gets answers") {
    ServerLibrary lib("server-idle");
    Motexd d(lib.lib, {"--threads", "4", "--keep-alive-timeout", "60"});
    std::vector<std::unique_ptr<RawConn>> idle;
    for (int i = 0; i < 300; ++i) {
        idle.push_back(std::make_unique<RawConn>(d.port()));
        REQUIRE(idle.back()->ok());
        if (i % 2 == 0) {   // half of them idle after one answer, half before their first request
            REQUIRE(idle.back()->send(kHealth));
            REQUIRE(one_answer(*idle.back()).status == 200);
        }
    }
    // Longer than the pressure timeout (1 s) that closes waiting connections holding workers.
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    CHECK(metric(d, "motexd_idle_connections") >= 290);
    auto c = d.client();
    auto r = c.Get("/healthz");
    REQUIRE(r);
    CHECK(r->status == 200);
    size_t answered = 0;
    for (auto& conn : idle) {
        if (!conn->send(kHealth)) continue;
        if (one_answer(*conn).status == 200) ++answered;
    }
    CHECK(answered == idle.size());
}

TEST_CASE("idle: the keep-alive request limit counts requests across parks") {
    ServerLibrary lib("server-idle-limit");
    Motexd d(lib.lib, {"--keep-alive-requests", "3"});
    RawConn conn(d.port());
    REQUIRE(conn.ok());
    for (int i = 1; i <= 3; ++i) {
        // The pause lets the connection park between requests.
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        REQUIRE(conn.send(kHealth));
        auto r = one_answer(conn);
        REQUIRE(r.status == 200);
        INFO("request " << i);
        CHECK((r.header("Connection") == "close") == (i == 3));
    }
    CHECK(conn.read_all(5000).empty());   // then closed: EOF, nothing more
}

TEST_CASE("idle: a parked connection is closed at its idle timeout") {
    ServerLibrary lib("server-idle-timeout");
    Motexd d(lib.lib, {"--keep-alive-timeout", "1"});
    RawConn conn(d.port());
    REQUIRE(conn.send(kHealth));
    REQUIRE(one_answer(conn).status == 200);
    // Closed by the parker within the timeout (bounded wait, generous for a loaded machine).
    REQUIRE(conn.readable(10000));
    char b;
    CHECK(::recv(conn.fd(), &b, 1, 0) == 0);
    CHECK(metric(d, "motexd_idle_connections") == 0);
}

TEST_CASE("idle: with --pacers 0 connections wait on their workers as before") {
    ServerLibrary lib("server-idle-off");
    Motexd d(lib.lib, {"--pacers", "0", "--keep-alive-timeout", "60"});
    RawConn conn(d.port());
    REQUIRE(conn.send(kHealth));
    REQUIRE(one_answer(conn).status == 200);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    CHECK(metric(d, "motexd_idle_connections") == 0);
    REQUIRE(conn.send(kHealth));
    CHECK(one_answer(conn).status == 200);
}

TEST_CASE("idle: clients that stop reading long bodies do not hold a small pool for the write timeout") {
    ServerLibrary lib("server-idle-stall");
    // Without the stall rule /healthz would wait for the 60 s write timeout of one of them.
    Motexd d(lib.lib, {"--threads", "4", "--write-timeout", "60"});
    std::vector<std::unique_ptr<RawConn>> stalled;
    for (int i = 0; i < 8; ++i) {
        stalled.push_back(std::make_unique<RawConn>(d.port()));
        const int small = 4096;
        ::setsockopt(stalled.back()->fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
        REQUIRE(stalled.back()->send("GET /v1/textures/flag/frames?n=10000&seed=" + std::to_string(i + 1) +
                                     " HTTP/1.1\r\nHost: x\r\n\r\n"));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    httplib::Client c("127.0.0.1", d.port());
    c.set_read_timeout(20);
    auto r = c.Get("/healthz");
    REQUIRE(r);
    CHECK(r->status == 200);
}

TEST_CASE("idle: --max-connections refuses the connection past the limit with a 503, and counts closes") {
    ServerLibrary lib("server-idle-maxconn");
    Motexd d(lib.lib, {"--max-connections", "10"});
    // One keep-alive connection reads /metrics (a new one per scrape would race the count), and
    // nine idle ones make ten: the limit.
    httplib::Client mc("127.0.0.1", d.port());
    mc.set_keep_alive(true);
    mc.set_read_timeout(20);
    auto scraped = [&](const std::string& name) {
        auto r = mc.Get("/metrics");
        REQUIRE(r);
        REQUIRE(r->status == 200);
        const auto p = r->body.find("\n" + name + " ");
        return p == std::string::npos ? -1.0 : std::stod(r->body.substr(p + name.size() + 2));
    };
    REQUIRE(scraped("motexd_open_connections") == 1);
    std::vector<std::unique_ptr<RawConn>> idle;
    for (int i = 0; i < 9; ++i) {
        idle.push_back(std::make_unique<RawConn>(d.port()));
        REQUIRE(idle.back()->ok());
    }
    REQUIRE(wait_for([&] { return scraped("motexd_open_connections") == 10; }, std::chrono::seconds(10)));
    RawConn over(d.port());
    REQUIRE(over.ok());
    const RawResponse r = parse_raw(over.read_all(5000));
    CHECK(r.status == 503);
    CHECK(r.header("Retry-After") == "1");
    CHECK(nlohmann::json::parse(r.body)["error"]["code"] == "too_many_connections");
    // A closed connection frees its place: the next one is served.
    idle.pop_back();
    idle.pop_back();
    REQUIRE(wait_for([&] { return scraped("motexd_open_connections") <= 9; }, std::chrono::seconds(10)));
    CHECK(scraped("motexd_connections_refused_total") >= 1);
    RawConn next(d.port());
    REQUIRE(next.send(kHealth));
    CHECK(one_answer(next).status == 200);
}
