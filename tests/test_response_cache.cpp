// ResponseCache (server/response_cache.h): admission on the second request of a key, one
// capture at a time, LRU eviction by bytes, the size cap, and the counters.
#include <catch2/catch.hpp>

#include "server/response_cache.h"

using namespace motex::server;

namespace {
std::shared_ptr<const CachedResponse> body_of(size_t bytes, uint64_t frames = 1) {
    auto r = std::make_shared<CachedResponse>();
    r->body.assign(bytes, 0xab);
    r->frames = frames;
    return r;
}
}   // namespace

TEST_CASE("a disabled cache admits and keeps nothing", "[response_cache]") {
    ResponseCache c(0);
    CHECK_FALSE(c.enabled());
    CHECK(c.admit("k", 10) == nullptr);
    CHECK(c.admit("k", 10) == nullptr);
    c.put("k", body_of(10));
    CHECK(c.get("k") == nullptr);
    CHECK(c.bytes() == 0);
    CHECK(c.misses() == 0);   // get() on a disabled cache is not a miss
}

TEST_CASE("a key is admitted on its second request, then hits", "[response_cache]") {
    ResponseCache c(64 << 10);
    CHECK(c.get("k") == nullptr);
    CHECK(c.admit("k", 100) == nullptr);   // first: only remembered
    CHECK(c.get("k") == nullptr);
    auto token = c.admit("k", 100);   // second: capture it
    REQUIRE(token != nullptr);
    c.put("k", body_of(100, 7));
    token.reset();
    auto hit = c.get("k");
    REQUIRE(hit != nullptr);
    CHECK(hit->body.size() == 100);
    CHECK(hit->frames == 7);
    CHECK(c.hits() == 1);
    CHECK(c.misses() == 2);
    CHECK(c.bytes() == 100);
}

TEST_CASE("one capture at a time, the key stays seen meanwhile", "[response_cache]") {
    ResponseCache c(64 << 10);
    c.admit("a", 10);
    c.admit("b", 10);
    auto ta = c.admit("a", 10);
    REQUIRE(ta != nullptr);
    CHECK(c.admit("b", 10) == nullptr);   // a capture is running
    ta.reset();
    CHECK(c.admit("b", 10) != nullptr);   // b was still seen
}

TEST_CASE("bodies over 1/64 of the capacity are never admitted", "[response_cache]") {
    ResponseCache c(6400);
    CHECK(c.admit("big", 101) == nullptr);
    CHECK(c.admit("big", 101) == nullptr);
    c.admit("ok", 100);
    CHECK(c.admit("ok", 100) != nullptr);
}

TEST_CASE("eviction is least recently used, by bytes", "[response_cache]") {
    ResponseCache c(250);
    c.put("a", body_of(100));
    c.put("b", body_of(100));
    REQUIRE(c.get("a") != nullptr);   // a is now the most recent
    c.put("c", body_of(100));         // 300 > 250: b goes
    CHECK(c.get("b") == nullptr);
    CHECK(c.get("a") != nullptr);
    CHECK(c.get("c") != nullptr);
    CHECK(c.bytes() == 200);
}

TEST_CASE("a second put of the same key keeps the first", "[response_cache]") {
    ResponseCache c(1000);
    c.put("k", body_of(10));
    c.put("k", body_of(20));
    REQUIRE(c.get("k") != nullptr);
    CHECK(c.get("k")->body.size() == 10);
    CHECK(c.bytes() == 10);
}
