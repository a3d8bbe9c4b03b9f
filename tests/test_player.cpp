#include <catch2/catch.hpp>
#include <cstring>
#include <vector>

#include "core/format/error.h"
#include "core/runtime/playback_params.h"
#include "core/runtime/player.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

struct Step {
    uint32_t source;
    uint16_t step;
    std::vector<uint8_t> bytes;
    bool operator==(const Step&) const = default;
};

std::vector<Step> play(Player& p, int n) {
    std::vector<Step> out;
    for (int i = 0; i < n; ++i) {
        const PlayedFrame& f = p.next();
        out.push_back({f.source_frame, f.step, {f.encoded.begin(), f.encoded.end()}});
    }
    return out;
}

}   // namespace

TEST_CASE("same texture and seed give the same frames, other seeds diverge") {
    auto tex = test::demo_texture("flag");
    auto cache = std::make_shared<MorphCache>();
    Player a(tex, cache, 42), b(tex, std::make_shared<MorphCache>(), 42), c(tex, cache, 43);
    auto sa = play(a, 600), sb = play(b, 600), sc = play(c, 600);
    CHECK(sa == sb);
    // Different seeds: different sequences within a few transitions.
    size_t first_difference = 0;
    while (first_difference < sa.size() && sa[first_difference] == sc[first_difference]) ++first_difference;
    CHECK(first_difference < 200);
}

TEST_CASE("a cursor resumes exactly at every index") {
    auto tex = test::demo_texture("tree");
    auto cache = std::make_shared<MorphCache>();
    Player reference(tex, cache, 7);
    std::vector<Cursor> cursors;
    std::vector<Step> frames;
    for (int i = 0; i < 400; ++i) {
        cursors.push_back(reference.cursor());
        const PlayedFrame& f = reference.next();
        CHECK(f.index == uint64_t(i));
        frames.push_back({f.source_frame, f.step, {f.encoded.begin(), f.encoded.end()}});
    }
    for (int i = 0; i < 400; i += 7) {
        Player resumed(tex, std::make_shared<MorphCache>(), decode_cursor(encode_cursor(cursors[i])));
        auto rest = play(resumed, 400 - i);
        INFO("resumed at " << i);
        REQUIRE(std::equal(rest.begin(), rest.end(), frames.begin() + i));
    }
}

TEST_CASE("playback never stops and leaves through transitions, with the right flags") {
    auto tex = test::demo_texture("tree");
    Player p(tex, std::make_shared<MorphCache>(), 1);
    uint32_t transitions = 0, synthesized = 0;
    for (int i = 0; i < 3000; ++i) {
        const PlayedFrame& f = p.next();
        REQUIRE(f.positions != nullptr);
        REQUIRE(!f.encoded.empty());
        transitions += f.transition_start;
        if (f.source_frame == kNoFrame) {
            ++synthesized;
            CHECK(f.step >= 1);
            CHECK(f.step < f.transition.steps);
        }
    }
    CHECK(transitions > 10);
    (void)synthesized;
}

TEST_CASE("on-demand transitions land on the requested frame") {
    auto tex = test::demo_texture("flag");
    Player p(tex, std::make_shared<MorphCache>(), 3);
    for (int i = 0; i < 20; ++i) p.next();
    const uint32_t target = tex->frame_count() / 2;
    p.request_transition(target);
    bool landed = false;
    for (int i = 0; i < 200 && !landed; ++i) {
        const PlayedFrame& f = p.next();
        if (f.on_demand && f.source_frame == target) landed = true;
    }
    CHECK(landed);
    CHECK_THROWS_AS(p.request_transition(tex->frame_count()), UsageError);
}

TEST_CASE("invalid cursors are rejected") {
    auto flag = test::demo_texture("flag");
    auto tree = test::demo_texture("tree");
    auto cache = std::make_shared<MorphCache>();
    Player p(flag, cache, 5);
    for (int i = 0; i < 10; ++i) p.next();
    Cursor c = p.cursor();
    CHECK_THROWS_AS(Player(tree, cache, c), CursorError);   // another texture
    Cursor bad = c;
    bad.frame = flag->frame_count();
    CHECK_THROWS_AS(Player(flag, cache, bad), CursorError);
    bad = c;
    bad.step = 2;
    bad.transition = Transition{1, 2, 3, TransitionKind::Spline};   // not one of the texture's transitions
    CHECK_THROWS_AS(Player(flag, cache, bad), CursorError);
    bad = c;
    bad.pending = flag->frame_count() + 5;
    CHECK_THROWS_AS(Player(flag, cache, bad), CursorError);
}

TEST_CASE("cursors naming more work than this texture would plan are rejected") {
    auto flag = test::demo_texture("flag");
    auto cache = std::make_shared<MorphCache>();
    Player p(flag, cache, 5);
    for (int i = 0; i < 10; ++i) p.next();
    uint32_t landing = flag->frame_count() / 2;
    while (!flag->playable(landing)) ++landing;
    Cursor bad = p.cursor();
    bad.step = 1;
    bad.flags = kCursorOnDemand;
    bad.pending = kNoFrame;
    // Feasible and <= 1000 steps: what a forged cursor could force before (~6 s of CPU each).
    bad.transition = Transition{0, landing, 1000, TransitionKind::Spline};
    CHECK_THROWS_AS(Player(flag, cache, bad), CursorError);
    bad.transition.steps = uint16_t(playback_params(*flag).limits.max_steps + 1);
    CHECK_THROWS_AS(Player(flag, cache, bad), CursorError);
    // A blend whose landing window starts before frame 0 (read 2^32 frames away before).
    bad.transition = Transition{0, 1, 4, TransitionKind::Blend};
    CHECK_THROWS_AS(Player(flag, cache, bad), CursorError);
    // What the planner itself makes resumes.
    bad.transition = plan_on_demand(*flag, 0, landing);
    if (bad.transition.steps > 1) {
        Player ok(flag, cache, bad);
        CHECK(ok.next().step == 1);
    }
}

TEST_CASE("synthesized frames are computed once and shared through the cache") {
    auto tex = test::demo_texture("tree");
    auto cache = std::make_shared<MorphCache>();
    for (uint64_t seed = 0; seed < 4; ++seed) {
        Player p(tex, cache, seed);
        for (int i = 0; i < 1000; ++i) p.next();
    }
    CHECK(cache->misses() <= tex->transitions().size() + 4);
    CHECK(cache->hits() > 0);
}
