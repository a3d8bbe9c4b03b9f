// Issue 12: every frame the player returns is a weighted sum of at most four source frames, and
// its terms say which. Checked on every demo and shared clip, for every transition of the graph,
// on-demand transitions and long walks: the terms rebuild the player's positions (in double, as
// a client would) within 1e-6 of the bounding-box diagonal, they are well formed, and they are
// deterministic per seed and across resumes. terms_of's formulas: tests/test_terms_of.cpp.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <type_traits>
#include <vector>

#include "core/tools/demo.h"
#include "core/runtime/frame_terms.h"
#include "core/io/load_animation.h"
#include "core/runtime/morph.h"
#include "core/runtime/playback_params.h"
#include "core/runtime/player.h"
#include "proto/weights.h"
#include "tests/frame_terms_checks.h"
#include "tests/test_support.h"

using namespace motex;
using test::check_well_formed;
using test::diagonal;
using test::rebuild_error;

namespace {

// Checks every frame a texture's player returns; keeps the worst error and what it saw.
struct Checker {
    std::shared_ptr<const MotionTexture> tex;
    FrameView src;
    double diag = 1, worst = 0;
    size_t frames = 0, synthesized = 0;
    bool kinds[size_t(kLastTransitionKind) + 1] = {};
    explicit Checker(std::shared_ptr<const MotionTexture> t)
        : tex(std::move(t)),
          src{tex->positions().data(), tex->frame_count(), tex->vertex_count()},
          diag(diagonal(tex->positions().data(), tex->positions().size())) {}

    void check(const PlayedFrame& f) {
        ++frames;
        check_well_formed(f.terms, tex->frame_count());
        if (f.source_frame != kNoFrame) {
            // Source frames (cut and transition landings included) are themselves.
            CHECK(f.terms == FrameTerms::source(f.source_frame));
            if (f.transition_start) kinds[size_t(f.transition.kind)] = true;
        } else {
            ++synthesized;
            kinds[size_t(f.transition.kind)] = true;
            CHECK(f.terms == terms_of(tex->frame_count(), f.transition, f.step));
        }
        const double e = rebuild_error(src, f.terms, f.positions);
        worst = std::max(worst, e);
        if (e > 1e-6 * diag) {
            INFO("index " << f.index << " transition " << f.transition.from << " -> " << f.transition.landing << " ("
                          << f.transition.steps << " steps, " << to_string(f.transition.kind) << ") step " << f.step);
            CHECK(e <= 1e-6 * diag);
        }
    }
    void report(const std::string& what) const {
        std::printf("frame terms %s: %zu frames (%zu synthesized), worst |terms - positions| / diagonal %.3g\n",
                    what.c_str(), frames, synthesized, worst / diag);
    }
};

// Plays every transition of the graph through the player, resumed just before it.
void every_graph_transition(Checker& c) {
    auto cache = std::make_shared<MorphCache>();
    for (const Transition& t : c.tex->transitions()) {
        Cursor cur;
        cur.texture = c.tex->version_id();
        cur.seed = 5;
        cur.transition = t;
        if (t.steps == 1) {   // a cut: its landing is the next frame
            cur.frame = t.landing;
            cur.flags = kCursorCutLanding;
        } else {
            cur.frame = t.from;
            cur.step = 1;
        }
        Player p(c.tex, cache, cur);
        for (uint32_t k = 1; k <= t.steps; ++k) {
            const PlayedFrame& f = p.next();
            REQUIRE(f.transition.same_path(t));
            REQUIRE(f.step == k);
            c.check(f);
        }
    }
}

// Asks for many targets in turn, each after a few normal frames, and plays into each.
void on_demand_targets(Checker& c, uint64_t seed) {
    Player p(c.tex, std::make_shared<MorphCache>(), seed);
    const uint32_t n = c.tex->frame_count();
    // 40 targets (fewer under MOTEX_TEST_SCALE: each plans an on-demand spline, the costly part
    // of this test under the sanitizers).
    const uint32_t stride = std::max<uint32_t>(1, n / uint32_t(test::scaled(40)));
    size_t landed = 0, asked = 0;
    for (uint32_t target = (uint32_t(seed) % stride); target < n; target += stride) {
        if (!c.tex->playable(target)) continue;
        for (int i = 0; i < 3; ++i) c.check(p.next());
        p.request_transition(target);
        ++asked;
        for (int i = 0; i < 2 * kMaxTransitionSteps; ++i) {
            const PlayedFrame& f = p.next();
            c.check(f);
            if (f.on_demand && f.source_frame == target && f.step == f.transition.steps) {
                ++landed;
                break;
            }
        }
    }
    CHECK(asked > 0);
    CHECK(landed == asked);
}

// A long walk per seed: checked, the same terms from a fresh player (and cache), and resumed
// mid-transition from cursors to the same terms.
void long_walks(Checker& c, int frames) {
    const std::vector<uint64_t> seeds = {1, 987654321, 2, 3};
    for (size_t s = 0; s < size_t(test::scaled(int(seeds.size()))); ++s) {
        const uint64_t seed = seeds[s];
        auto cache = std::make_shared<MorphCache>();
        Player a(c.tex, cache, seed), b(c.tex, std::make_shared<MorphCache>(), seed);
        std::vector<FrameTerms> seq;
        std::vector<Cursor> mid;   // cursors whose next frame is step >= 2 of a transition
        bool any_mid = false;
        for (int i = 0; i < frames; ++i) {
            const Cursor cur = a.cursor();
            // Every fifth frame's cursor inside a transition, and the first one whatever its index
            // (a short walk, MOTEX_TEST_SCALE, may hold only a few transitions).
            if (cur.step >= 2 && mid.size() < 24 && (mid.empty() || i % 5 == 0)) mid.push_back(cur);
            any_mid = any_mid || cur.step >= 2;
            const PlayedFrame& fa = a.next();
            c.check(fa);
            seq.push_back(fa.terms);
            const PlayedFrame& fb = b.next();
            REQUIRE(fb.terms == fa.terms);
            REQUIRE(std::memcmp(fb.positions, fa.positions, c.src.floats_per_frame() * sizeof(float)) == 0);
        }
        INFO("seed " << seed);
        CHECK(mid.empty() == !any_mid);
        if (frames >= 3000) CHECK(any_mid);   // full-length walks always pass through transitions
        for (const Cursor& cur : mid) {
            Player r(c.tex, std::make_shared<MorphCache>(), decode_cursor(encode_cursor(cur)));
            for (uint64_t i = cur.index; i < std::min<uint64_t>(seq.size(), cur.index + 150); ++i) {
                const PlayedFrame& f = r.next();
                REQUIRE(f.index == i);
                REQUIRE(f.terms == seq[i]);
            }
        }
    }
}

void check_texture(std::shared_ptr<const MotionTexture> tex, const std::string& name, int walk = 3000) {
    Checker c(std::move(tex));
    every_graph_transition(c);
    const size_t graph_frames = c.frames;
    CHECK(graph_frames > 0);
    on_demand_targets(c, 1);
    on_demand_targets(c, 2);
    long_walks(c, test::scaled(walk));
    CHECK(c.synthesized > 0);
    c.report(name + " (" + std::to_string(c.tex->transitions().size()) + " graph transitions)");
}

std::shared_ptr<const MotionTexture> shared(const std::string& sub) {
    // Absent shared data: the test is reported as skipped (exit 77), never as passed.
    return test::shared_texture(sub);
}

}   // namespace

TEST_CASE("frame terms: demo flag") { check_texture(test::demo_texture("flag"), "flag"); }
TEST_CASE("frame terms: demo tree") { check_texture(test::demo_texture("tree"), "tree"); }
TEST_CASE("frame terms: demo collapse") { check_texture(test::demo_texture("collapse"), "collapse"); }
TEST_CASE("frame terms: demo performer") { check_texture(test::demo_texture("performer"), "performer"); }
TEST_CASE("frame terms: demo drape") { check_texture(test::demo_texture("drape"), "drape"); }

TEST_CASE("frame terms: the demos' graphs have cuts, splines, blends and retraces, and all are covered") {
    bool kinds[size_t(kLastTransitionKind) + 1] = {};
    size_t demos = 0;
    for (const char* const* name = demo_names(); *name; ++name, ++demos) {
        Checker c(test::demo_texture(*name));
        every_graph_transition(c);
        for (size_t i = 0; i <= size_t(kLastTransitionKind); ++i) kinds[i] |= c.kinds[i];
    }
    CHECK(demos == 5);   // a new demo needs its own test case above
    CHECK(kinds[size_t(TransitionKind::Cut)]);
    CHECK(kinds[size_t(TransitionKind::Spline)]);
    CHECK(kinds[size_t(TransitionKind::Blend)]);
    CHECK(kinds[size_t(TransitionKind::Retrace)]);   // the long ways back of collapse, drape, performer
}

// Drape's opening falls fast and its end is still: from frame 0 no length up to the on-demand cap
// keeps the source's tempo to its last frames. The plan was then no transition (a cut from 0 to
// 0): frame 0 played twice and the request was dropped.
TEST_CASE("frame terms: an on-demand target no length can reach at the source's tempo is still reached") {
    auto tex = test::demo_texture("drape");
    const uint32_t target = tex->frame_count() - 2;
    REQUIRE(tex->playable(0));
    REQUIRE(tex->playable(target));
    Checker c(tex);
    Cursor cur;
    cur.texture = tex->version_id();
    cur.seed = 3;
    cur.frame = 0;
    cur.run = 1;
    Player p(tex, std::make_shared<MorphCache>(), cur);
    p.request_transition(target);   // planned after frame 0
    REQUIRE(p.next().source_frame == 0);
    bool landed = false;
    for (int i = 0; i < 2 * kMaxTransitionSteps && !landed; ++i) {
        const PlayedFrame& f = p.next();
        c.check(f);
        INFO("index " << f.index);
        REQUIRE(f.on_demand);
        REQUIRE(f.source_frame != 0);   // frame 0 is not played again
        landed = f.source_frame == target;
    }
    CHECK(landed);
}

TEST_CASE("frame terms: horse-gallop") { check_texture(shared("horse-gallop"), "horse-gallop"); }
TEST_CASE("frame terms: pdance") { check_texture(shared("pdance"), "pdance"); }
TEST_CASE("frame terms: morph-sphere glTF") {
    check_texture(shared("morph-sphere/gltf/AnimatedMorphSphere.gltf"), "morph-sphere");
}
TEST_CASE("frame terms: morph-cube glTF") {
    check_texture(shared("morph-cube/gltf/AnimatedMorphCube.gltf"), "morph-cube");
}

// encoding=weights carries the player's own FrameTerms (core/format/frame_terms.h): no
// converter between them, and a payload parses back to the terms it was written from.
static_assert(std::is_same_v<decltype(proto::parse_weights({})), FrameTerms>);
TEST_CASE("frame terms: a played frame's terms cross the wire unchanged") {
    auto tex = test::demo_texture("flag");
    Player p(tex, std::make_shared<MorphCache>(), 7);
    int synthesized = 0;
    for (int i = 0; i < 600; ++i) {
        const PlayedFrame& f = p.next();
        synthesized += f.source_frame == kNoFrame;
        uint8_t payload[proto::kMaxWeightsPayload];
        const size_t n = proto::write_weights_payload(payload, f.terms);
        REQUIRE(n == proto::kWeightsHeaderSize + f.terms.count * proto::kWeightTermSize);
        CHECK(proto::parse_weights({payload, n}) == f.terms);
    }
    CHECK(synthesized > 0);   // blends and splines crossed too, not only source frames
}
