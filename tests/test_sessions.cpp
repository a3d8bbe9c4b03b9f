// Sessions and Session (server/sessions.h) without HTTP: limits as SessionError, claims,
// removal and expiry, and the session's player behind its own lock.
#include <catch2/catch.hpp>
#include <thread>

#include "core/runtime/morph_cache.h"
#include "server/sessions.h"
#include "test_support.h"

using namespace motex;
using namespace motex::server;

namespace {
std::shared_ptr<Entry> demo_entry() {
    auto e = std::make_shared<Entry>();
    e->id = "flag";
    e->texture = test::demo_texture("flag");
    return e;
}
std::shared_ptr<MorphCache> cache() { return std::make_shared<MorphCache>(size_t(16) << 20); }
}   // namespace

TEST_CASE("create, get, remove, ids are unguessable capabilities", "[sessions]") {
    Sessions all(10, 3600, 5);
    auto e = demo_entry();
    auto a = all.create(e, cache(), 42);
    auto b = all.create(e, cache(), 42);
    CHECK(a->id.rfind("s-", 0) == 0);
    CHECK(a->id.size() == 2 + 32);
    CHECK(a->id != b->id);
    CHECK(a->seed == 42);
    CHECK(all.size() == 2);
    CHECK(all.get(a->id) == a);
    CHECK(all.get("s-nope") == nullptr);
    CHECK(all.remove(a->id));
    CHECK(a->closed);
    CHECK_FALSE(all.remove(a->id));
    CHECK(all.size() == 1);
}

TEST_CASE("limits are SessionError, not HTTP errors", "[sessions]") {
    auto e = demo_entry();
    SECTION("max sessions") {
        Sessions all(2, 3600, 7);
        all.create(e, cache(), 1, nullptr, "a");
        all.create(e, cache(), 2, nullptr, "b");
        try {
            all.create(e, cache(), 3, nullptr, "c");
            FAIL("no SessionError");
        } catch (const SessionError& err) {
            CHECK(err.kind == SessionError::Kind::Full);
            CHECK(err.retry_after == 7);
        }
    }
    SECTION("per client") {
        Sessions all(10, 3600, 5, 2);
        auto s1 = all.create(e, cache(), 1, nullptr, "10.0.0.1");
        all.create(e, cache(), 2, nullptr, "10.0.0.1");
        all.create(e, cache(), 3, nullptr, "10.0.0.2");   // another client is not limited
        try {
            all.create(e, cache(), 4, nullptr, "10.0.0.1");
            FAIL("no SessionError");
        } catch (const SessionError& err) {
            CHECK(err.kind == SessionError::Kind::ClientLimit);
        }
        REQUIRE(all.remove(s1->id));   // frees one of the client's places
        CHECK_NOTHROW(all.create(e, cache(), 5, nullptr, "10.0.0.1"));
    }
}

TEST_CASE("a session has one claim at a time", "[sessions]") {
    Sessions all(10, 3600, 5);
    auto s = all.create(demo_entry(), cache(), 9);
    {
        SessionClaim claim(s);
        CHECK(s->streaming);
        try {
            SessionClaim second(s);
            FAIL("claimed twice");
        } catch (const SessionError& err) {
            CHECK(err.kind == SessionError::Kind::Busy);
        }
    }
    CHECK_FALSE(s->streaming);
    CHECK_NOTHROW(SessionClaim{s});
}

TEST_CASE("the session's player: advance, cursor, a start from a cursor", "[sessions]") {
    Sessions all(10, 3600, 5);
    auto e = demo_entry();
    auto s = all.create(e, cache(), 1234);
    auto [start, end] = s->advance(25);
    CHECK(start.index == 0);
    CHECK(end.index == 25);
    CHECK(s->cursor() == end);
    // A session made from that cursor continues at the same state, with its seed.
    auto t = all.create(e, cache(), 0, &end);
    CHECK(t->seed == 1234);
    CHECK(t->cursor() == end);
    CHECK(t->next().index == s->next().index);
    CHECK(s->start_stream(false).index == 26);
}

TEST_CASE("idle sessions are swept, streaming ones are not", "[sessions]") {
    Sessions all(10, 60, 5);
    auto e = demo_entry();
    auto idle = all.create(e, cache(), 1);
    auto busy = all.create(e, cache(), 2);
    SessionClaim claim(busy);
    // Last used two idle timeouts ago.
    const int64_t long_ago = (std::chrono::steady_clock::now() - std::chrono::minutes(2)).time_since_epoch().count();
    idle->last_used = long_ago;
    busy->last_used = long_ago;
    all.sweep();
    CHECK(idle->closed);
    CHECK_FALSE(busy->closed);
    CHECK(all.get(busy->id) == busy);
}

TEST_CASE("concurrent steering and playing are ordered by the session's lock", "[sessions]") {
    Sessions all(10, 3600, 5);
    auto s = all.create(demo_entry(), cache(), 77);
    const uint32_t frames = s->entry->texture->frame_count();
    std::thread steer([&] {
        for (uint32_t i = 0; i < 200; ++i) {
            try {
                s->request_transition(i % frames);
            } catch (const std::exception&) {   // UsageError: not reachable from here
            }
            (void)s->cursor();
        }
    });
    uint64_t last = 0;
    for (int i = 0; i < 500; ++i) last = s->next().index;
    steer.join();
    CHECK(last == 499);
    CHECK(s->cursor().index == 500);
}
