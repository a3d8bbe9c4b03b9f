// terms_of (core/runtime/frame_terms.h, issue 12) on a synthetic clip: source frames and cuts,
// a spline's four frames at the clip's ends, equal frames merged, braked, retrace and blend steps, long
// splines, and apply()'s one rounding. Played frames on real clips: tests/test_frame_terms.cpp.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/runtime/frame_terms.h"
#include "core/runtime/morph.h"
#include "tests/frame_terms_checks.h"

using namespace motex;
using test::check_well_formed;
using test::diagonal;
using test::rebuild_error;

namespace {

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

TEST_CASE("terms_of: a retrace plays the source path backwards between two turns to rest") {
    Circles c;
    const FrameView s = c.view();
    const size_t m = s.floats_per_frame();
    const double diag = diagonal(c.pos.data(), c.pos.size());
    const Transition t{50, 30, 26, TransitionKind::Retrace};   // 20 frames back, turns of 3 steps
    REQUIRE(t.turn_steps() == 3u);
    REQUIRE(feasible(s, t));
    std::vector<float> mid = synthesize(s, t);
    auto at = [&](uint16_t k) { return k == 0 ? s.frame(50) : k == 26 ? s.frame(30) : mid.data() + (k - 1) * m; };
    for (uint16_t k = 1; k < 26; ++k) {
        const FrameTerms terms = terms_of(c.frames, t, k);
        check_well_formed(terms, c.frames);
        CHECK(terms.count <= 2);   // two neighbouring frames at most
        CHECK(rebuild_error(s, terms, at(k)) <= 1e-6 * diag);
        if (k >= 3 && k <= 23) {   // between the turns: the source frames themselves, backwards
            REQUIRE(terms.count == 1);
            CHECK(terms.term[0].frame == 50u - (k - 3u));
        }
    }
    // Continuity at both ends: tau = from + 1 - 1/3 after `from`, landing - 1 + 1/3 before `landing`.
    CHECK(frames_of(terms_of(c.frames, t, 1)) == std::vector<uint32_t>{50, 51});
    CHECK(terms_of(c.frames, t, 1).term[1].weight == Approx(2.0 / 3));
    CHECK(frames_of(terms_of(c.frames, t, 25)) == std::vector<uint32_t>{29, 30});
    CHECK(terms_of(c.frames, t, 25).term[1].weight == Approx(1.0 / 3));
    // An odd turn rests on one repeated frame at its middle (tau(1) == tau(2)): no step turns round.
    for (size_t i = 0; i < m; ++i) CHECK(at(1)[i] == Approx(at(2)[i]).margin(1e-6));
    for (size_t i = 0; i < m; ++i) CHECK(at(24)[i] == Approx(at(25)[i]).margin(1e-6));
}

TEST_CASE("terms_of: a retrace extrapolates past the clip's ends along its end steps") {
    Circles c;
    const FrameView s = c.view();
    const size_t m = s.floats_per_frame();
    const Transition t{59, 0, 69, TransitionKind::Retrace};   // last frame back to 0, turns of 5
    REQUIRE(feasible(s, t));
    std::vector<float> mid = synthesize(s, t);
    // tau(1) = 59 + 1 - 1/5: past the last frame, along its last step.
    const FrameTerms first = terms_of(c.frames, t, 1);
    check_well_formed(first, c.frames);
    REQUIRE(frames_of(first) == std::vector<uint32_t>{58, 59});
    for (size_t i = 0; i < m; ++i)
        CHECK(mid[i] == Approx(s.frame(59)[i] + 0.8 * (s.frame(59)[i] - s.frame(58)[i])).margin(1e-5));
    // tau(T - 1) = 0 - 1 + 1/5: before frame 0, along its first step.
    const FrameTerms last = terms_of(c.frames, t, 68);
    check_well_formed(last, c.frames);
    REQUIRE(frames_of(last) == std::vector<uint32_t>{0, 1});
    for (size_t i = 0; i < m; ++i)
        CHECK(mid[67 * m + i] == Approx(s.frame(0)[i] - 0.8 * (s.frame(1)[i] - s.frame(0)[i])).margin(1e-5));
    // Records a retrace cannot play: forwards, no steps left to turn in, an odd remainder.
    CHECK_FALSE(feasible(s, Transition{30, 50, 24, TransitionKind::Retrace}));
    CHECK_FALSE(feasible(s, Transition{50, 30, 20, TransitionKind::Retrace}));
    CHECK_FALSE(feasible(s, Transition{50, 30, 23, TransitionKind::Retrace}));
    CHECK(Transition{50, 30, 23, TransitionKind::Retrace}.turn_steps() == 0u);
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
