// The engine's quality targets, measured the way `motex analyze` reports them, on the demos and
// (when ../shared/data is present) on real animations made by others.
#include <catch2/catch.hpp>

#include "core/analysis.h"
#include "core/io/load_animation.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

void check_quality(std::shared_ptr<const MotionTexture> tex, const std::string& name) {
    for (uint64_t seed : {1ull, 2ull, 3ull, 12345678901234ull}) {
        QualityReport r = analyze_playback(tex, seed, 2000);
        INFO(name << " seed " << seed << ": " << to_json(r).dump());
        CHECK(r.finite);
        CHECK(r.accel_ratio <= 1.5);
        CHECK(r.output_flips <= r.source_flips + 0.02);
        CHECK(r.coverage >= 0.9);
        CHECK(r.period == 0);
        CHECK(r.transitions > 0);
    }
}

}  // namespace

TEST_CASE("quality: demo flag") { check_quality(test::demo_texture("flag"), "flag"); }
TEST_CASE("quality: demo tree") { check_quality(test::demo_texture("tree"), "tree"); }

// A long one-shot clip: its opening is reached only through a few jumps back.
TEST_CASE("quality: demo tree, 300 frames") { check_quality(test::demo_texture("tree", 300), "tree-300"); }

TEST_CASE("quality: horse-gallop") {
    auto dir = test::shared_data("horse-gallop");
    if (!dir) return;
    check_quality(test::build_in_memory(load_animation(dir->string(), {})), "horse-gallop");
}

TEST_CASE("quality: pdance") {
    auto dir = test::shared_data("pdance");
    if (!dir) return;
    auto tex = test::build_in_memory(load_animation(dir->string(), {}));
    check_quality(tex, "pdance");
    // The naive loop is what motex must beat: its jump from the last frame to the first.
    CHECK(analyze_loop(*tex, 2000).accel_ratio > 3.0);
}

// A short one-shot clip whose forced exit once landed so near the end that playback looped there.
TEST_CASE("quality: first 20 frames of pdance") {
    auto dir = test::shared_data("pdance");
    if (!dir) return;
    MeshSequence seq = load_animation(dir->string(), {});
    seq.frame_count = 20;
    seq.positions.resize(size_t(20) * seq.floats_per_frame());
    check_quality(test::build_in_memory(seq), "pdance-20");
}

TEST_CASE("quality: morph-sphere glTF") {
    auto file = test::shared_data("morph-sphere/gltf/AnimatedMorphSphere.gltf");
    if (!file) return;
    check_quality(test::build_in_memory(load_animation(file->string(), {})), "morph-sphere");
}
