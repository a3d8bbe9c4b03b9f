// Crafted .mtex files that pass the content hash (written by serialize_mtex, which checks only
// ranges) but describe work playback cannot do: open() must reject every one with an error
// naming the file and offset, before a player or the morph cache touches it.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/format/draco_codec.h"
#include "core/format/error.h"
#include "core/runtime/morph_cache.h"
#include "core/runtime/motion_texture.h"
#include "core/offline/mtex_file.h"
#include "core/runtime/playback_params.h"
#include "core/runtime/player.h"

using namespace motex;

namespace {

// `frames` frames of `vertices` points moving smoothly (two triangles use the first six);
// every frame playable, no transitions.
MtexContents contents(uint32_t frames, uint32_t vertices = 6) {
    MtexContents c;
    c.frame_count = frames;
    c.vertex_count = vertices;
    c.fps = 24;
    c.metadata = {{"name", "crafted"},
                  {"fps", 24},
                  {"params", nlohmann::json::object()},
                  {"stats", nlohmann::json::object()},
                  {"frame_count", frames},
                  {"vertex_count", vertices}};
    c.triangles = {0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4};
    for (uint32_t f = 0; f < frames; ++f)
        for (uint32_t v = 0; v < vertices; ++v)
            c.positions.insert(c.positions.end(), {float(v % 3), float(v / 3), 0.1f * std::sin(0.3f * float(f + v))});
    c.cost.assign(size_t(frames) * frames, 1.0f);
    c.playable.assign(frames, 1);
    const size_t per = size_t(vertices) * 3;
    for (uint32_t f = 0; f < frames; ++f)
        c.encoded_frames.push_back(encode_frame(c.positions.data() + f * per, vertices, DracoSettings{}));
    c.encoded_topology = encode_topology(c.positions.data(), vertices, c.triangles, DracoSettings{});
    return c;
}

std::shared_ptr<const MotionTexture> open_contents(const MtexContents& c) {
    return MotionTexture::from_bytes(serialize_mtex(c), "crafted.mtex");
}

void expect_rejected(const MtexContents& c, const std::string& needle) {
    try {
        (void)open_contents(c);
        FAIL("accepted a hostile texture; expected: " << needle);
    } catch (const InputError& e) {
        INFO(e.what());
        CHECK(e.file() == "crafted.mtex");
        CHECK(e.location().rfind("offset ", 0) == 0);
        CHECK(std::string(e.what()).find(needle) != std::string::npos);
    }
}

}   // namespace

TEST_CASE("hostile mtex: transition records that synthesize() cannot play are rejected on open") {
    auto c = contents(6);
    std::string needle;
    // Each of these crashed or read out of bounds on playback before open() checked feasibility.
    SECTION("blend landing < steps - 1 (read ~2^32 frames before the data)") {
        c.transitions = {{0, 1, 4, TransitionKind::Blend, 0, 1, 1}};
        needle = "fewer than steps - 1";
    }
    SECTION("blend past the last frame") {
        c.transitions = {{4, 5, 3, TransitionKind::Blend, 0, 1, 1}};
        needle = "runs past the last frame";
    }
    SECTION("spline of 1 step, cut of 3") {
        c.transitions = {{1, 3, 1, TransitionKind::Spline, 0, 1, 1}};
        needle = "at least 2 steps";
    }
    SECTION("cut of 3 steps") {
        c.transitions = {{1, 3, 3, TransitionKind::Cut, 0, 1, 1}};
        needle = "exactly 1 step";
    }
    SECTION("longer than the texture's playback.max_steps (default 64) allows") {
        const uint16_t longest = max_record_steps(64, c.frame_count);
        c.transitions = {{0, 3, uint16_t(longest + 1), TransitionKind::Spline, 0, 1, 1}};
        needle = "longer than the " + std::to_string(longest) + " steps the texture's playback.max_steps allows";
    }
    SECTION("65535 steps: an 877 MB cache entry on horse-gallop") {
        c.metadata["playback"] = {{"max_steps", 1000}};
        c.transitions = {{0, 3, 65535, TransitionKind::Spline, 0, 1, 1}};
        needle = "steps the texture's playback.max_steps allows";
    }
    SECTION("NaN weight") {
        c.transitions = {{0, 3, 2, TransitionKind::Spline, 0, 1, std::numeric_limits<float>::quiet_NaN()}};
        needle = "weight must be a finite number";
    }
    SECTION("negative weight") {
        c.transitions = {{0, 3, 2, TransitionKind::Spline, 0, 1, -1}};
        needle = "weight must be a finite number";
    }
    expect_rejected(c, needle);
}

TEST_CASE(
    "hostile mtex: a one-frame texture is rejected (a spline's tangents, or the morph out of its dead end, read frame "
    "1)") {
    auto c = contents(1);
    c.transitions = {{0, 0, 2, TransitionKind::Spline, 0, 1, 1}};
    expect_rejected(c, "at least 2 frames");
    c.transitions.clear();
    expect_rejected(c, "at least 2 frames");
}

TEST_CASE("hostile mtex: META playback and draco outside the builder's ranges are rejected") {
    auto c = contents(6);
    std::string needle;
    SECTION("max_steps 65535") {
        c.metadata["playback"] = {{"max_steps", 65535}};
        needle = "playback.max_steps";
    }
    SECTION("max_steps 0") {
        c.metadata["playback"] = {{"max_steps", 0}};
        needle = "playback.max_steps";
    }
    SECTION("max_steps not an integer") {
        c.metadata["playback"] = {{"max_steps", 2.5}};
        needle = "an integer";
    }
    SECTION("max_accel negative") {
        c.metadata["playback"] = {{"max_accel", -1}};
        needle = "playback.max_accel";
    }
    SECTION("max_accel a string") {
        c.metadata["playback"] = {{"max_accel", "0"}};
        needle = "playback.max_accel";
    }
    SECTION("leave_probability 2") {
        c.metadata["playback"] = {{"leave_probability", 2}};
        needle = "playback.leave_probability";
    }
    SECTION("unknown mode") {
        c.metadata["playback"] = {{"mode", "teleport"}};
        needle = "playback.mode";
    }
    SECTION("playback not an object") {
        c.metadata["playback"] = 3;
        needle = "\"playback\" must be an object";
    }
    SECTION("draco quantization 99") {
        c.metadata["draco"] = {{"quantization_bits", 99}};
        needle = "draco.quantization_bits";
    }
    SECTION("draco speed a string") {
        c.metadata["draco"] = {{"speed", "fast"}};
        needle = "draco.speed";
    }
    SECTION("fps 1e6") {
        c.fps = 1e6f;
        needle = "\"fps\" is above";
    }
    expect_rejected(c, needle);
}

TEST_CASE("playback_params clamps whatever it reads to the builder's ranges") {
    nlohmann::json meta = {
        {"playback", {{"max_steps", 65535}, {"leave_probability", 7}, {"max_accel", -3}, {"mode", 12}}}};
    PlaybackParams p = playback_params(meta);
    CHECK(p.limits.max_steps == kMaxTransitionSteps);
    CHECK(p.leave_probability == 1.0f);
    CHECK(p.limits.max_accel == 0.0f);
    CHECK(p.mode == TransitionMode::Auto);
    meta["playback"] = {{"max_steps", "lots"}, {"max_flip_share", 1e300}};
    p = playback_params(meta);
    CHECK(p.limits.max_steps == 64);
    CHECK(std::isfinite(p.limits.max_flip_share));
}

TEST_CASE("hostile mtex: every transition of an accepted crafted texture plays") {
    auto c = contents(8);
    c.metadata["playback"] = {{"max_steps", 5}};
    // The edges of what is allowed: blend windows touching frame 0 and the last frame.
    c.transitions = {{0, 4, 5, TransitionKind::Blend, 0, 1, 1},
                     {3, 1, 5, TransitionKind::Spline, 0, 1, 1},
                     {3, 7, 5, TransitionKind::Spline, 0, 1, 1},
                     {4, 1, 1, TransitionKind::Cut, 0, 1, 1},
                     {5, 2, 2, TransitionKind::Blend, 0, 1, 1}};
    auto tex = open_contents(c);
    MorphCache cache;
    for (const Transition& t : tex->transitions()) {
        auto m = cache.get(*tex, t);
        CHECK(m->encoded.size() == t.steps - 1u);
        for (float x : m->positions) CHECK(std::isfinite(x));
    }
}

TEST_CASE("hostile mtex: the limits in META cannot make on-demand planning unbounded") {
    // max_steps 1000 with max_accel 0: no length fits, so the planner measures every length it
    // may. On 100,000 vertices that was ~1000^2 x 100,000 vertex-frames (minutes, under the
    // session's lock); planning is now capped at steps^2 x vertices <= 4e7: 20 steps.
    auto c = contents(8, 100000);
    c.metadata["playback"] = {{"max_steps", 1000}, {"max_accel", 0}, {"max_flip_share", 0}};
    auto tex = open_contents(c);
    const Transition t = plan_on_demand(*tex, 1, 6);
    CHECK(t.steps >= 1);
    CHECK(t.steps <= 20);
}
