#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/runtime/morph.h"
#include "core/runtime/motion_stats.h"

using namespace motex;

namespace {

// One vertex per column moving on circles with different phases: smooth, known motion.
struct Circles {
    uint32_t frames = 200, vertices = 50;
    std::vector<float> pos;
    Circles() {
        pos.resize(size_t(frames) * vertices * 3);
        for (uint32_t f = 0; f < frames; ++f)
            for (uint32_t v = 0; v < vertices; ++v) {
                float a = 0.15f * float(f) + 0.3f * float(v);
                float* p = &pos[(size_t(f) * vertices + v) * 3];
                p[0] = std::cos(a) + float(v);
                p[1] = std::sin(a);
                p[2] = 0.01f * float(f);
            }
    }
    FrameView view() const { return {pos.data(), frames, vertices}; }
};

}   // namespace

TEST_CASE("spline frames start and end on the joined source frames") {
    Circles c;
    FrameView src = c.view();
    Transition t{10, 40, 6, TransitionKind::Spline};
    REQUIRE(feasible(src, t));
    std::vector<float> mid = synthesize(src, t);
    REQUIRE(mid.size() == 5u * src.floats_per_frame());
    // A 1-step spline would be the landing frame itself; a long one moves gradually: the first
    // synthesized frame is near `from` and the last near `landing`.
    double d_first = 0, d_last = 0;
    for (size_t i = 0; i < src.floats_per_frame(); ++i) {
        d_first = std::max<double>(d_first, std::fabs(mid[i] - src.frame(10)[i]));
        d_last = std::max<double>(d_last, std::fabs(mid[4 * src.floats_per_frame() + i] - src.frame(40)[i]));
    }
    CHECK(d_first < 0.5);
    CHECK(d_last < 0.5);
}

TEST_CASE("blend frames mix the two playing windows") {
    Circles c;
    FrameView src = c.view();
    Transition t{10, 40, 4, TransitionKind::Blend};
    REQUIRE(feasible(src, t));
    std::vector<float> mid = synthesize(src, t);
    // k = 2 of 4: smoothstep(0.5) = 0.5: halfway between frames 12 and 38.
    for (size_t i = 0; i < src.floats_per_frame(); ++i)
        CHECK(mid[src.floats_per_frame() + i] == Approx(0.5f * (src.frame(12)[i] + src.frame(38)[i])).margin(1e-5));
    CHECK_FALSE(feasible(src, Transition{198, 40, 4, TransitionKind::Blend}));   // window past the end
    CHECK_FALSE(feasible(src, Transition{10, 40, 1, TransitionKind::Spline}));
    CHECK_FALSE(feasible(src, Transition{10, 40, 2, TransitionKind::Cut}));
    CHECK_FALSE(feasible(src, Transition{10, 200, 2, TransitionKind::Spline}));
}

TEST_CASE("a transition to the natural next frame is a cut within limits") {
    Circles c;
    FrameView src = c.view();
    MorphLimits limits = morph_limits(source_stats(src), 1.0f, 0.0f, 64);
    MorphPlan p = plan_to(src, 20, 21, TransitionMode::Auto, limits);
    CHECK(p.within_limits);
    CHECK(p.transition.kind == TransitionKind::Cut);
    CHECK(p.transition.steps == 1);
}

TEST_CASE("far jumps get longer transitions, within the source's acceleration") {
    Circles c;
    FrameView src = c.view();
    MotionStats stats = source_stats(src);
    MorphLimits limits = morph_limits(stats, 1.0f, 0.05f, 64);
    // Acceleration alone (a jump 7 frames ahead cannot keep the source's tempo: that check is
    // tested below).
    limits.speed_band = 0;
    MorphPlan near = plan_matched(src, 20, 18, TransitionMode::Spline, limits);
    MorphPlan far = plan_matched(src, 20, 27, TransitionMode::Spline, limits);
    INFO("far: steps " << far.transition.steps << " accel " << far.max_accel << " of " << limits.max_accel << " flips "
                       << far.flip_share);
    REQUIRE(near.within_limits);
    REQUIRE(far.within_limits);
    CHECK(far.transition.steps >= near.transition.steps);
    CHECK(far.max_accel <= limits.max_accel);
    // The landing keeps the timing: match + steps.
    CHECK(far.transition.landing == 27u + far.transition.steps);
    // measure() agrees with the plan.
    MorphPlan again = measure(src, far.transition, limits);
    CHECK(again.max_accel == Approx(far.max_accel));
}

TEST_CASE("motion stats: second difference and flips") {
    // Three frames of 100 vertices: 30 reverse, 70 keep going, plus static vertices that don't count.
    const uint32_t nv = 110;
    std::vector<float> a(nv * 3, 0), b(nv * 3, 0), c(nv * 3, 0);
    for (uint32_t v = 0; v < 100; ++v) {
        b[3 * v] = 1;
        c[3 * v] = v < 30 ? 0.0f : 2.0f;
    }
    CHECK(flip_share(a.data(), b.data(), c.data(), nv, 0.1f) == Approx(0.3f));
    CHECK(max_second_difference(a.data(), b.data(), c.data(), nv) == Approx(2.0f));
    // Nothing moving: no flips reported.
    CHECK(flip_share(a.data(), a.data(), a.data(), nv, 0.1f) == 0.0f);
}

// Issue 9: a body that slows, stops and comes back reverses while moving slowly; a floor on the
// moving share or a threshold tied to the RMS step hides it.
TEST_CASE("reversal share counts every moving vertex, however few move") {
    const uint32_t nv = 1000;
    std::vector<float> a(nv * 3, 0), b(nv * 3, 0), c(nv * 3, 0);
    for (uint32_t v = 0; v < 5; ++v) b[3 * v] = 1;   // 0.5 % of the vertices move out and back
    CHECK(flip_share(a.data(), b.data(), c.data(), nv, 0.1f) == 0.0f);
    CHECK(reversal_share(a.data(), b.data(), c.data(), nv, 0.1f) == 1.0f);
    CHECK(mean_step_length(a.data(), b.data(), nv) == Approx(0.005f));
}

// A morph between distant poses moves at the source's tempo: not an ease over many frames.
TEST_CASE("a long transition moves at the source's speed") {
    Circles c;
    FrameView src = c.view();
    MotionStats stats = source_stats(src);
    MorphLimits limits = morph_limits(stats, 1.0f, 0.01f, 400);
    MorphPlan p = plan_to(src, 190, 5, TransitionMode::Spline, limits);   // the drift z makes them far apart
    INFO("steps " << p.transition.steps << " speed ratio " << p.speed_ratio << " accel " << p.max_accel);
    REQUIRE(p.within_limits);
    CHECK(p.speed_ratio <= limits.speed_band);
    CHECK(p.speed_ratio * limits.speed_band >= 1.0f);
    // Without the tempo check, the slowest smooth spline would do as well: the check matters.
    MorphLimits loose = limits;
    loose.speed_band = 0;
    MorphPlan slow = measure(src, Transition{190, 5, uint16_t(4 * p.transition.steps), TransitionKind::Spline}, limits);
    CHECK_FALSE(slow.within_limits);
    CHECK(measure(src, slow.transition, loose).within_limits);
}

TEST_CASE("a way back from an end still moving away comes to rest first (braked), sooner than a spline") {
    // A one-shot fall from rest (critically damped) still settling at its last frame: every
    // vertex still moves down, a little, and the way back goes up.
    const uint32_t frames = 60, vertices = 100;
    std::vector<float> pos(size_t(frames) * vertices * 3);
    for (uint32_t f = 0; f < frames; ++f)
        for (uint32_t v = 0; v < vertices; ++v) {
            float* p = &pos[(size_t(f) * vertices + v) * 3];
            p[0] = float(v) / vertices;
            const float t = float(f) / 8.0f;
            p[1] = (1.0f + 0.2f * float(v) / vertices) * (1.0f + t) * std::exp(-t);
            p[2] = 0;
        }
    const FrameView src{pos.data(), frames, vertices};
    const MorphLimits limits = morph_limits(source_stats(src), 1.0f, 0.01f, 200);
    const MorphPlan automatic = plan_to(src, frames - 1, 0, TransitionMode::Auto, limits);
    INFO(to_string(automatic.transition.kind) << " " << automatic.transition.steps << " steps, flips "
                                              << automatic.flip_share << ", speed " << automatic.speed_ratio);
    REQUIRE(automatic.within_limits);
    CHECK(automatic.transition.kind == TransitionKind::Braked);
    CHECK(automatic.flip_share <= limits.max_flip_share);
    // A plain spline of that length turns the falling vertices round at speed.
    Transition plain = automatic.transition;
    plain.kind = TransitionKind::Spline;
    const MorphPlan spline = measure(src, plain, limits);
    CHECK(spline.flip_share > limits.max_flip_share);
}
