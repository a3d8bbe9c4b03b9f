// The engine's quality targets, measured the way `motex analyze` reports them (core/tools/analysis.h,
// the judge's definitions), on every demo and (when ../shared/data is present) on real
// animations made by others. Default settings everywhere: nothing here is tuned per clip.
#include <catch2/catch.hpp>
#include <vector>

#include "core/tools/analysis.h"
#include "core/tools/demo.h"
#include "core/io/load_animation.h"
#include "core/offline/mtex_file.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

// Targets: accel <= 1.2x source, reversals <= source + 0.01, coverage >= 0.95, speed ratio
// 0.8-1.25, both KS distances <= 0.2, no fixed period, no attractor: every clip below meets all
// of them (README "Quality"; the last gaps, KS accel on one-shots whose way back was a long
// spline, closed with retraces).
const uint64_t kSeeds[] = {1ull, 12345678901234ull, 2ull, 3ull};

// The seeds a run checks: all four, or the first ones under MOTEX_TEST_SCALE (the sanitizer
// runs: the same 2,000-frame walks and thresholds per seed, fewer seeds).
std::vector<uint64_t> seeds() { return {kSeeds, kSeeds + test::scaled(4)}; }

void check_quality(std::shared_ptr<const MotionTexture> tex, const std::string& name) {
    for (uint64_t seed : seeds()) {
        QualityReport r = analyze_playback(tex, seed, 2000);
        INFO(name << " seed " << seed << ": " << to_json(r).dump());
        CHECK(r.finite);
        CHECK(r.accel_ratio <= 1.2);
        CHECK(r.output_flips <= r.source_flips + 0.01);
        CHECK(r.coverage >= 0.95);
        CHECK(r.speed_ratio >= 0.8);
        CHECK(r.speed_ratio <= 1.25);
        CHECK(r.ks_accel <= 0.2);
        CHECK(r.ks_speed <= 0.2);
        CHECK(r.period == 0);
        CHECK(r.worst_stretch <= 2.0);   // no attractor
        CHECK(r.transitions > 0);
    }
}

std::shared_ptr<const MotionTexture> shared(const std::string& sub) {
    // Absent shared data: the test is reported as skipped (exit 77), never as passed.
    return test::shared_texture(sub);
}

}   // namespace

TEST_CASE("quality: demo flag") { check_quality(test::demo_texture("flag"), "flag"); }
TEST_CASE("quality: demo tree") { check_quality(test::demo_texture("tree"), "tree"); }

// A long one-shot clip: its opening is reached only through a few jumps back.
TEST_CASE("quality: demo tree, 300 frames") { check_quality(test::demo_texture("tree", 300), "tree-300"); }

// Hard one-shots whose end is far from their start (the stuck-ending, slow-motion and
// slow-reversal failures of issue 9).
// Their ways back are retraces of the source (KS accel 0.21-0.33 with long splines before).
TEST_CASE("quality: demo collapse") { check_quality(test::demo_texture("collapse"), "collapse"); }
TEST_CASE("quality: demo performer") { check_quality(test::demo_texture("performer"), "performer"); }
TEST_CASE("quality: demo drape") { check_quality(test::demo_texture("drape"), "drape"); }
// Hard cases the defaults were not tuned on: the same demos, other lengths.
// A cloth that falls in 45 frames is still settling at its end (its way back has to come to rest
// first, a braked transition; and its way into frame 0 used to leave from a frame reached only by
// a landing: coverage 0.60).
TEST_CASE("quality: demo drape, 45 frames (still settling at the end)") {
    // Its tempo is met since its ways back are ranked by the loop they close (speed 0.57 before).
    check_quality(test::demo_texture("drape", 45), "drape-45");
}
// A 40-frame flag whose opening (the wave building up) no way back reaches at the source's
// tempo: frames 0-9 were not playable (coverage 0.78); a retrace to frame 0 now reaches them
// (a slow way in did before, at KS accel 0.21-0.24).
TEST_CASE("quality: demo flag, 40 frames (an opening unlike the rest)") {
    check_quality(test::demo_texture("flag", 40), "flag-40");
}

TEST_CASE("quality: horse-gallop") {
    if (auto tex = shared("horse-gallop")) check_quality(tex, "horse-gallop");
}

TEST_CASE("quality: pdance") {
    auto tex = shared("pdance");
    if (!tex) return;
    check_quality(tex, "pdance");   // KS accel met since its ways back are ranked by the loop they close
    // The naive loop is what motex must beat: its jump from the last frame to the first.
    CHECK(analyze_loop(*tex, 2000).accel_ratio > 3.0);
    // Less morph, more source.
    CHECK(analyze_playback(tex, 1, 2000).synthesized_share <= 0.4);
}

// A short one-shot clip whose forced exit once landed so near the end that playback looped there.
static std::shared_ptr<const MotionTexture> first_20_of_pdance() {
    const auto dir = test::require_shared_data("pdance");
    const auto bytes = test::cached_mtex("first 20 frames of " + dir.string(), [&] {
        MeshSequence seq = load_animation(dir.string(), {});
        seq.frame_count = 20;
        seq.positions.resize(size_t(20) * seq.floats_per_frame());
        return serialize_mtex(build_texture(seq, {}));
    });
    return MotionTexture::from_bytes(bytes, "pdance-20.mtex");
}

TEST_CASE("quality: first 20 frames of pdance") {
    if (auto tex = first_20_of_pdance()) check_quality(tex, "pdance-20");
}

// Few transition locations pass the morph checks here: the walk check must admit more (no
// fixed period, full coverage on every seed).
TEST_CASE("quality: morph-sphere glTF") {
    if (auto tex = shared("morph-sphere/gltf/AnimatedMorphSphere.gltf")) check_quality(tex, "morph-sphere");
}

TEST_CASE("quality: morph-cube glTF") {
    if (auto tex = shared("morph-cube/gltf/AnimatedMorphCube.gltf")) check_quality(tex, "morph-cube");
}

TEST_CASE("quality: loops are mostly source") {
    if (auto tex = shared("horse-gallop")) CHECK(analyze_playback(tex, 1, 2000).synthesized_share <= 0.15);
}

TEST_CASE("analysis: Kolmogorov-Smirnov statistic") {
    CHECK(ks_statistic({1, 2, 3}, {1, 2, 3}) == 0.0);
    CHECK(ks_statistic({1, 2, 3}, {10, 20}) == 1.0);
    CHECK(ks_statistic({1, 2, 3, 4}, {3, 4, 5, 6}) == Approx(0.5));
}

// A one-shot's last -> first step is no step; a loop's is (the playing-on-repeat texture of the
// tree jumps; analyze_loop of a loop does not).
TEST_CASE("analysis: a one-shot's wrap is not a source step") {
    auto tex = test::demo_texture("tree");
    QualityReport r = analyze_loop(*tex, 2000);
    CHECK_FALSE(r.source_loop);
    CHECK(r.accel_ratio > 3.0);
}
