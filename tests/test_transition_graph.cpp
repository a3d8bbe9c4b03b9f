#include <catch2/catch.hpp>

#include "core/transition_graph.h"
#include "tests/test_support.h"

using namespace motex;

TEST_CASE("strongly connected set: a one-shot clip with a jump back keeps the loop only") {
    // 10 frames; 9 -> 4: frames 0..3 lead into the loop but cannot be returned to.
    std::vector<Transition> ts{{9, 4, 1, TransitionKind::Cut}, {2, 7, 1, TransitionKind::Cut}};
    std::vector<uint8_t> playable;
    restrict_to_strongly_connected(10, ts, playable);
    for (uint32_t f = 0; f < 10; ++f) CHECK(playable[f] == (f >= 4));
    REQUIRE(ts.size() == 1);   // 2 -> 7 leaves from outside the set
    CHECK(ts[0].from == 9);
}

TEST_CASE("demo textures: no dead ends and every playable frame has a way forward") {
    for (const char* name : {"flag", "tree"}) {
        auto tex = test::demo_texture(name);
        const uint32_t n = tex->frame_count();
        INFO(name);
        uint32_t playable = 0;
        for (uint32_t f = 0; f < n; ++f) {
            if (!tex->playable(f)) continue;
            ++playable;
            bool next = f + 1 < n && tex->playable(f + 1);
            bool jump = false;
            for (const Transition& t : tex->transitions_from(f)) jump |= tex->playable(t.landing);
            CHECK((next || jump));
        }
        CHECK(playable >= n * 9 / 10);
        CHECK(!tex->transitions_from(n - 1).empty());
        CHECK(tex->transitions().size() >= 3);
        for (const Transition& t : tex->transitions()) {
            CHECK(t.steps >= 1);
            CHECK(t.landing < n);
        }
    }
}

TEST_CASE("balanced weights favour choices that reach rarely visited frames") {
    // 40 frames, one-shot. Location 30 offers a jump to 20 (often visited) and to 2 (the opening,
    // otherwise reached only through 39 -> 0); both start equal.
    std::vector<Transition> ts{{30, 20, 1, TransitionKind::Cut, 0, 1.0f, 1.0f},
                               {30, 2, 1, TransitionKind::Cut, 0, 1.0f, 1.0f},
                               {39, 25, 1, TransitionKind::Cut, 0, 1.0f, 1.0f}};
    std::vector<uint8_t> playable(40, 1);
    balance_weights(40, ts, playable, 0.5f);
    const Transition* to20 = nullptr;
    const Transition* to2 = nullptr;
    for (const Transition& t : ts) {
        if (t.from == 30 && t.landing == 20) to20 = &t;
        if (t.from == 30 && t.landing == 2) to2 = &t;
    }
    REQUIRE(to20);
    REQUIRE(to2);
    CHECK(to2->weight > to20->weight);
    CHECK(to20->weight >= 0.05f);   // never starved
}
