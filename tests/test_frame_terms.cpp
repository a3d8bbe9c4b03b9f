// Issue 12: every frame the player returns is a weighted sum of at most four source frames, and
// its terms say which. Checked on every demo and shared clip, for every transition of the graph,
// on-demand transitions and long walks: the terms rebuild the player's positions (in double, as
// a client would) within 1e-6 of the bounding-box diagonal, they are well formed, and they are
// deterministic per seed and across resumes. Plus terms_of's edge cases on a synthetic clip.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "core/tools/demo.h"
#include "core/runtime/frame_terms.h"
#include "core/io/load_animation.h"
#include "core/runtime/morph.h"
#include "core/runtime/playback_params.h"
#include "core/runtime/player.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

double diagonal(const float* p, size_t floats) {
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (size_t i = 0; i < floats; ++i) {
        lo[i % 3] = std::min(lo[i % 3], double(p[i]));
        hi[i % 3] = std::max(hi[i % 3], double(p[i]));
    }
    return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                     (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

// Count 1..4, distinct ascending frames below frame_count, non-zero weights summing to 1.
void check_well_formed(const FrameTerms& terms, uint32_t frame_count) {
    REQUIRE(terms.count >= 1);
    REQUIRE(terms.count <= FrameTerms::kMax);
    double sum = 0;
    for (int i = 0; i < terms.count; ++i) {
        const FrameTerm& t = terms.term[size_t(i)];
        REQUIRE(t.frame < frame_count);
        if (i > 0) REQUIRE(terms.term[size_t(i) - 1].frame < t.frame);
        CHECK(t.weight != 0.0f);
        CHECK(std::isfinite(t.weight));
        sum += t.weight;
    }
    CHECK(std::fabs(sum - 1.0) <= 1e-5);
}

// The largest |sum of weight x source - positions| over all coordinates, in double.
double rebuild_error(const FrameView& src, const FrameTerms& terms, const float* positions) {
    double worst = 0;
    for (size_t i = 0; i < src.floats_per_frame(); ++i) {
        double s = 0;
        for (const FrameTerm& t : terms) s += double(t.weight) * double(src.frame(t.frame)[i]);
        worst = std::max(worst, std::fabs(s - double(positions[i])));
    }
    return worst;
}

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
    const uint32_t stride = std::max<uint32_t>(1, n / 40);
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
    for (uint64_t seed : {1ull, 2ull, 3ull, 987654321ull}) {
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

// Synthetic clip: vertices on circles, well away from the origin.
struct Circles {
    uint32_t frames = 60, vertices = 20;
    std::vector<float> pos;
    Circles() {
        pos.resize(size_t(frames) * vertices * 3);
        for (uint32_t f = 0; f < frames; ++f)
            for (uint32_t v = 0; v < vertices; ++v) {
                const float a = 0.21f * float(f) + 0.4f * float(v);
                float* p = &pos[(size_t(f) * vertices + v) * 3];
                p[0] = 3 + std::cos(a) + 0.1f * float(v);
                p[1] = 2 + std::sin(a);
                p[2] = 0.02f * float(f);
            }
    }
    FrameView view() const { return {pos.data(), frames, vertices}; }
};

// The spline of core/runtime/morph.cpp written out in double, independently of terms_of.
double hermite(const FrameView& s, const Transition& t, uint32_t k, size_t i) {
    const double T = t.steps, u = k / T;
    const double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = (u * u * u - 2 * u * u + u) * T;
    const double h01 = -2 * u * u * u + 3 * u * u, h11 = (u * u * u - u * u) * T;
    auto p = [&](uint32_t f) { return double(s.frame(f)[i]); };
    const double v0 = t.from == 0 ? p(1) - p(0) : p(t.from) - p(t.from - 1);
    const double v1 =
        t.landing + 1 == s.frame_count ? p(t.landing) - p(t.landing - 1) : p(t.landing + 1) - p(t.landing);
    return h00 * p(t.from) + h10 * v0 + h01 * p(t.landing) + h11 * v1;
}

std::vector<uint32_t> frames_of(const FrameTerms& terms) {
    std::vector<uint32_t> f;
    for (const FrameTerm& t : terms) f.push_back(t.frame);
    return f;
}

// Every step of a spline: well formed, and equal to the formula within float rounding.
void check_spline(const Circles& c, const Transition& t) {
    const FrameView s = c.view();
    const double diag = diagonal(c.pos.data(), c.pos.size());
    std::vector<float> mid = synthesize(s, t);
    for (uint16_t k = 1; k < t.steps; ++k) {
        const FrameTerms terms = terms_of(s.frame_count, t, k);
        INFO("spline " << t.from << " -> " << t.landing << " steps " << t.steps << " k " << k);
        check_well_formed(terms, s.frame_count);
        const float* out = mid.data() + (k - 1) * s.floats_per_frame();
        CHECK(rebuild_error(s, terms, out) <= 1e-6 * diag);
        for (size_t i = 0; i < s.floats_per_frame(); ++i)
            REQUIRE(std::fabs(out[i] - hermite(s, t, k, i)) <= 1e-6 * diag);
    }
}

}   // namespace

TEST_CASE("terms_of: source frames, cuts, steps out of range") {
    const Transition cut{10, 30, 1, TransitionKind::Cut};
    CHECK(terms_of(60, cut, 0) == FrameTerms::source(10));
    CHECK(terms_of(60, cut, 1) == FrameTerms::source(30));
    CHECK_THROWS_AS(terms_of(60, cut, 2), std::out_of_range);
    const Transition spline{10, 30, 6, TransitionKind::Spline};
    CHECK(terms_of(60, spline, 0) == FrameTerms::source(10));
    CHECK(terms_of(60, spline, 6) == FrameTerms::source(30));
    CHECK_THROWS_AS(terms_of(60, spline, 7), std::out_of_range);
}

TEST_CASE("terms_of: a spline's four frames, from == 0 and landing == last") {
    Circles c;
    const uint32_t last = c.frames - 1;
    CHECK(frames_of(terms_of(c.frames, {10, 40, 6, TransitionKind::Spline}, 3)) ==
          std::vector<uint32_t>{9, 10, 40, 41});
    // from == 0: v0 = p[1] - p[0]; landing == last: v1 = p[last] - p[last-1].
    CHECK(frames_of(terms_of(c.frames, {0, 40, 6, TransitionKind::Spline}, 3)) == std::vector<uint32_t>{0, 1, 40, 41});
    CHECK(frames_of(terms_of(c.frames, {10, last, 6, TransitionKind::Spline}, 3)) ==
          std::vector<uint32_t>{9, 10, last - 1, last});
    // Ascending even when landing is before from (a way back).
    CHECK(frames_of(terms_of(c.frames, {last, 0, 8, TransitionKind::Spline}, 5)) ==
          std::vector<uint32_t>{0, 1, last - 1, last});
    for (const Transition& t :
         {Transition{10, 40, 6, TransitionKind::Spline}, Transition{0, 40, 6, TransitionKind::Spline},
          Transition{10, last, 6, TransitionKind::Spline}, Transition{last, 0, 8, TransitionKind::Spline},
          Transition{0, last, 20, TransitionKind::Spline}})
        check_spline(c, t);
}

TEST_CASE("terms_of: equal frames merge (from - 1 == landing, from == landing, from + 1 == landing)") {
    Circles c;
    // from - 1 == landing: landing + 1 == from as well, so two frames remain.
    CHECK(frames_of(terms_of(c.frames, {10, 9, 4, TransitionKind::Spline}, 2)) == std::vector<uint32_t>{9, 10});
    CHECK(frames_of(terms_of(c.frames, {10, 10, 4, TransitionKind::Spline}, 2)) == std::vector<uint32_t>{9, 10, 11});
    CHECK(frames_of(terms_of(c.frames, {10, 11, 4, TransitionKind::Spline}, 2)) ==
          std::vector<uint32_t>{9, 10, 11, 12});
    // A blend whose two windows are the same frames: that frame, weight 1.
    const Transition same{10, 14, 4, TransitionKind::Blend};
    for (uint16_t k = 1; k < 4; ++k) CHECK(terms_of(c.frames, same, k) == FrameTerms::source(10 + k));
    for (const Transition& t :
         {Transition{10, 9, 4, TransitionKind::Spline}, Transition{10, 10, 4, TransitionKind::Spline},
          Transition{10, 11, 4, TransitionKind::Spline}, Transition{1, 0, 5, TransitionKind::Spline},
          Transition{c.frames - 1, c.frames - 2, 5, TransitionKind::Spline}})
        check_spline(c, t);
}

TEST_CASE("terms_of: steps == 2") {
    Circles c;
    // u = 1/2: h00 = h01 = 1/2, h10 = 1/8 x 2, h11 = -1/8 x 2.
    const FrameTerms s = terms_of(c.frames, {10, 40, 2, TransitionKind::Spline}, 1);
    REQUIRE(frames_of(s) == std::vector<uint32_t>{9, 10, 40, 41});
    CHECK(s.term[0].weight == -0.25f);
    CHECK(s.term[1].weight == 0.75f);
    CHECK(s.term[2].weight == 0.75f);
    CHECK(s.term[3].weight == -0.25f);
    check_spline(c, {10, 40, 2, TransitionKind::Spline});
    // Blend: smoothstep(1/2) = 1/2 of frames from + 1 and landing - 1.
    const FrameTerms b = terms_of(c.frames, {10, 40, 2, TransitionKind::Blend}, 1);
    REQUIRE(frames_of(b) == std::vector<uint32_t>{11, 39});
    CHECK(b.term[0].weight == 0.5f);
    CHECK(b.term[1].weight == 0.5f);
}

TEST_CASE("terms_of: a braked transition slows evenly to rest, then splines from rest") {
    Circles c;
    const FrameView s = c.view();
    const Transition t{50, 30, 12, TransitionKind::Braked};   // brakes over 4 steps
    REQUIRE(t.braking_steps() == 4u);
    REQUIRE(feasible(s, t));
    std::vector<float> mid = synthesize(s, t);
    const size_t m = s.floats_per_frame();
    const float *x = s.frame(50), *prev = s.frame(49);
    for (uint16_t k = 1; k < 12; ++k) {
        const FrameTerms terms = terms_of(c.frames, t, k);
        check_well_formed(terms, c.frames);
        CHECK(terms.count <= 4);
        CHECK(rebuild_error(s, terms, mid.data() + (k - 1) * m) <= 1e-6 * diagonal(c.pos.data(), c.pos.size()));
        if (k <= 4) {   // braking: two frames, x_from + g v_from with g = k - k^2 / 8
            CHECK(frames_of(terms) == std::vector<uint32_t>{49, 50});
            const double g = k - k * k / 8.0;
            for (size_t i = 0; i < m; ++i)
                CHECK(mid[(k - 1) * m + i] == Approx(x[i] + g * (x[i] - prev[i])).margin(1e-5));
        }
    }
    // The steps shrink to rest at the end of braking: the last braking step is 1/8 of v_from,
    // and the spline leaves from rest (its steps grow).
    auto step = [&](const float* a, const float* b) {
        double sum = 0;
        for (size_t i = 0; i < m; ++i) sum += double(b[i] - a[i]) * (b[i] - a[i]);
        return std::sqrt(sum);
    };
    const double v = step(prev, x);
    CHECK(step(mid.data() + 2 * m, mid.data() + 3 * m) == Approx(v / 8).epsilon(1e-3));
    CHECK(step(mid.data() + 3 * m, mid.data() + 4 * m) < step(mid.data() + 5 * m, mid.data() + 6 * m));
    // Leaving frame 0 uses v0 = p[1] - p[0] as splines do; too short a transition is refused.
    check_well_formed(terms_of(c.frames, {0, 30, 9, TransitionKind::Braked}, 2), c.frames);
    CHECK_FALSE(feasible(s, Transition{50, 30, 2, TransitionKind::Braked}));
}

TEST_CASE("terms_of: blend steps are the two playing windows, smoothstep weighted") {
    Circles c;
    const Transition t{10, 40, 5, TransitionKind::Blend};
    const FrameView s = c.view();
    std::vector<float> mid = synthesize(s, t);
    for (uint16_t k = 1; k < 5; ++k) {
        const FrameTerms terms = terms_of(c.frames, t, k);
        const double u = k / 5.0, w = u * u * (3 - 2 * u);
        REQUIRE(frames_of(terms) == std::vector<uint32_t>{10u + k, 35u + k});
        CHECK(terms.term[0].weight == Approx(1 - w).margin(1e-7));
        CHECK(terms.term[1].weight == Approx(w).margin(1e-7));
        check_well_formed(terms, c.frames);
        CHECK(rebuild_error(s, terms, mid.data() + (k - 1) * s.floats_per_frame()) <=
              1e-6 * diagonal(c.pos.data(), c.pos.size()));
    }
}

// A 1,000-step spline's tangent weights reach ~150: rounded one by one to float, their sum would
// be off 1 by ~1e-5, shifting a frame far from the origin by that times its distance.
TEST_CASE("terms_of: the weights of long splines still sum to 1") {
    double worst = 0;
    for (uint16_t steps : {64, 333, 1000})
        for (uint16_t k = 1; k < steps; ++k) {
            const FrameTerms terms = terms_of(2000, {500, 1200, steps, TransitionKind::Spline}, k);
            double sum = 0;
            for (const FrameTerm& t : terms) sum += t.weight;
            worst = std::max(worst, std::fabs(sum - 1));
        }
    CHECK(worst <= 1e-7);
}

TEST_CASE("apply: one rounding of the double sum, terms in order") {
    Circles c;
    const FrameView s = c.view();
    for (uint16_t k = 1; k < 9; ++k) {
        const FrameTerms terms = terms_of(c.frames, {20, 50, 9, TransitionKind::Spline}, k);
        std::vector<float> out(s.floats_per_frame());
        apply(s, terms, out.data());
        for (size_t i = 0; i < out.size(); ++i) {
            double sum = 0;
            for (const FrameTerm& t : terms) sum += double(t.weight) * double(s.frame(t.frame)[i]);
            REQUIRE(out[i] == float(sum));
        }
    }
    std::vector<float> out(s.floats_per_frame());
    apply(s, FrameTerms::source(7), out.data());
    CHECK(std::memcmp(out.data(), s.frame(7), out.size() * sizeof(float)) == 0);
    CHECK_THROWS_AS(apply(s, FrameTerms{}, out.data()), std::invalid_argument);
}

// The hard one-shots (collapse, performer, drape) included: their exits and ways back.
TEST_CASE("frame terms: demo flag") { check_texture(test::demo_texture("flag"), "flag"); }
TEST_CASE("frame terms: demo tree") { check_texture(test::demo_texture("tree"), "tree"); }
TEST_CASE("frame terms: demo collapse") { check_texture(test::demo_texture("collapse"), "collapse"); }
TEST_CASE("frame terms: demo performer") { check_texture(test::demo_texture("performer"), "performer"); }
TEST_CASE("frame terms: demo drape") { check_texture(test::demo_texture("drape"), "drape"); }

TEST_CASE("frame terms: the demos' graphs have cuts, splines and blends, and all are covered") {
    bool kinds[size_t(kLastTransitionKind) + 1] = {};
    size_t demos = 0;
    for (const char* const* name = demo_names(); *name; ++name, ++demos) {
        Checker c(test::demo_texture(*name));
        every_graph_transition(c);
        for (int i = 0; i < 3; ++i) kinds[i] |= c.kinds[i];
    }
    CHECK(demos == 5);   // a new demo needs its own test case above
    CHECK(kinds[size_t(TransitionKind::Cut)]);
    CHECK(kinds[size_t(TransitionKind::Spline)]);
    CHECK(kinds[size_t(TransitionKind::Blend)]);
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
