#include <catch2/catch.hpp>

#include "core/offline/transition_graph.h"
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

TEST_CASE("strongly connected set: a landing on a location does not reach that location's transitions") {
    // 12 frames (a one-shot): 11 -> 5 lands on 5, whose 5 -> 0 playback may take only after a
    // normal step 4 -> 5, and nothing returns before 5: frames 0..4 are not playable, 5 -> 0 is
    // dropped (drape at 45 frames: a third of its frames unreachable, coverage 0.60).
    std::vector<Transition> ts{{11, 5, 3, TransitionKind::Spline}, {5, 0, 4, TransitionKind::Spline}};
    std::vector<uint8_t> playable, leavable;
    restrict_to_strongly_connected(12, ts, playable, &leavable);
    for (uint32_t f = 0; f < 12; ++f) CHECK(playable[f] == (f >= 5));
    REQUIRE(ts.size() == 1);
    CHECK(ts[0].from == 11);
    CHECK_FALSE(leavable[5]);   // only ever reached by a landing
    for (uint32_t f = 6; f < 12; ++f) CHECK(leavable[f]);
    // Leaving 6 instead (reached normally after the landing on 5): 0..5 join the set.
    std::vector<Transition> ok{{11, 5, 3, TransitionKind::Spline}, {6, 0, 4, TransitionKind::Spline}};
    restrict_to_strongly_connected(12, ok, playable, &leavable);
    for (uint32_t f = 0; f < 12; ++f) CHECK(playable[f]);
    CHECK(ok.size() == 2);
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

// Issue 9: a one-shot's end circled through short morphs among its last frames. The simulated
// walk sees such an attractor.
TEST_CASE("simulated walk: an end that mostly circles back near itself is an attractor") {
    std::vector<Transition> ts{{39, 30, 1, TransitionKind::Cut, 0, 1.0f, 3.0f},
                               {39, 0, 1, TransitionKind::Cut, 0, 1.0f, 1.0f}};
    std::vector<uint8_t> playable(40, 1);
    WalkFigures w = simulate_walk(40, ts, playable, 0.5, 2000, 4);
    CHECK(w.worst_stretch > 2.0);
    CHECK(w.worst_start >= 25u);
    CHECK(w.coverage == 1.0);
    CHECK(w.synthesized_share == 0.0);   // cuts only
    // A way back to the start plays every frame equally.
    std::vector<Transition> back{{39, 0, 5, TransitionKind::Spline, 0, 1.0f, 1.0f}};
    w = simulate_walk(40, back, playable, 0.5, 2000, 4);
    CHECK(w.worst_stretch < 1.1);
    CHECK(w.synthesized_share == Approx(4.0 / 44.0).margin(0.01));
}

// Issue 9: morph-sphere's walk repeated with a fixed period; the walk check runs the judge's test.
TEST_CASE("simulated walk: a walk with no random decision is periodic, one with many is not") {
    std::vector<uint8_t> playable(40, 1);
    std::vector<Transition> forced{{39, 0, 5, TransitionKind::Spline, 0, 1.0f, 1.0f}};
    CHECK(simulate_walk(40, forced, playable, 0.5, 2000, 4).periodic_runs == 4);
    std::vector<Transition> many;
    for (uint32_t a = 4; a < 36; a += 4)
        many.push_back({a, a < 20 ? a + 12 : a - 16, 1, TransitionKind::Cut, 0, 1.0f, 1.0f});
    many.push_back({39, 0, 5, TransitionKind::Spline, 0, 1.0f, 1.0f});
    CHECK(simulate_walk(40, many, playable, 0.5, 2000, 4).periodic_runs == 0);
}

TEST_CASE("one-shot demos whose end is far from the start: ways back to early frames, no attractor") {
    for (const char* name : {"collapse", "drape", "performer", "tree"}) {
        auto tex = test::demo_texture(name);
        const uint32_t n = tex->frame_count();
        INFO(name << " " << tex->metadata()["stats"].dump());
        auto exits = tex->transitions_from(n - 1);
        REQUIRE(!exits.empty());
        for (const Transition& t : exits) CHECK(t.landing <= n / 2);
        const auto& walk = tex->metadata()["stats"]["walk"];
        CHECK(walk["worst_stretch"].get<double>() <= 2.0);
        CHECK(walk["coverage"].get<double>() >= 0.9);
        CHECK(tex->metadata()["stats"]["way_back"].size() == exits.size());
        // No two choices of one location land on the same frame (tree once had 36 -> 2 twice:
        // a transition into its rarest frame added beside an identical one).
        const auto& ts = tex->transitions();
        for (size_t i = 0; i < ts.size(); ++i)
            for (size_t j = i + 1; j < ts.size(); ++j)
                CHECK_FALSE((ts[i].from == ts[j].from && ts[i].landing == ts[j].landing));
    }
}

// Issue 9, KS accel on long one-shots: the walk estimates the judge's KS distances from each
// frame's step values. Synthesized frames that accelerate less than any source step (a long
// spline between distant poses) put their whole share between the two distributions.
TEST_CASE("simulated walk: the KS estimate of frames unlike the source is their share") {
    const uint32_t n = 40;
    std::vector<uint8_t> playable(n, 1);
    std::vector<Transition> back{{39, 0, 5, TransitionKind::Spline, 0, 1.0f, 1.0f}};
    StepValues v;
    for (uint32_t f = 0; f < n; ++f) {
        v.frame_accel.push_back(1.0f + float(f));   // every source step accelerates 1 .. 40
        v.frame_speed.push_back(1.0f);
    }
    v.source_accel = v.frame_accel;
    v.source_speed = v.frame_speed;
    v.accel = {std::vector<float>(4, 0.0f)};   // 4 synthesized frames, below every source step
    v.speed = {std::vector<float>(5, 1.0f)};   // at the source's speed
    WalkFigures w = simulate_walk(n, back, playable, 0.5, 2000, 4, &v);
    CHECK(w.ks_mean == Approx(w.synthesized_share).margin(0.01));
    CHECK(w.ks_max >= w.ks_mean);
    // The same frames accelerating like the source's middle steps: the distance is far smaller.
    v.accel = {std::vector<float>{10.0f, 18.0f, 26.0f, 34.0f}};
    CHECK(simulate_walk(n, back, playable, 0.5, 2000, 4, &v).ks_mean < 0.05);
    // Without values, nothing is estimated.
    CHECK(simulate_walk(n, back, playable, 0.5, 2000, 4).ks_mean == 0.0);
}

TEST_CASE("KS of sorted samples") {
    CHECK(ks_sorted({1, 2, 3}, {1, 2, 3}) == 0.0);
    CHECK(ks_sorted({1, 2, 3, 4}, {5, 6}) == 1.0);
    CHECK(ks_sorted({1, 2, 3, 4}, {2.5f, 10}) == Approx(0.5));
    CHECK(ks_sorted({}, {1}) == 1.0);
}
