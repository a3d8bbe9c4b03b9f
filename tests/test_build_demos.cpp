// The whole builder (core/offline/build.h) on every demo, in this build tree: the other tests
// read their textures from the build cache (test::cached_mtex), which CI's sanitizer runs share
// with the Release run, so this is where ASan, UBSan and TSan see a full build of each demo.
// Under MOTEX_TEST_SCALE the demos are shorter (same code paths, a smaller cost matrix).
#include <catch2/catch.hpp>
#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/offline/build.h"
#include "core/offline/mtex_file.h"
#include "core/runtime/motion_texture.h"
#include "core/runtime/player.h"
#include "core/tools/demo.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

// The build's own timings (stats "*_seconds") are the only metadata that may differ.
void zero_timings(nlohmann::json& j) {
    if (!j.is_object()) return;
    for (auto& [key, value] : j.items()) {
        if (key.size() > 8 && key.compare(key.size() - 8, 8, "_seconds") == 0) value = 0;
        zero_timings(value);
    }
}

std::vector<uint8_t> built_bytes(const MeshSequence& seq) {
    MtexContents m = build_texture(seq, {});
    zero_timings(m.metadata);
    return serialize_mtex(m);
}

void build_twice(const std::string& name, int frames) {
    const MeshSequence seq = make_demo(name, std::max(16, test::scaled(frames)));
    INFO(name << ", " << seq.frame_count << " frames");
    const std::vector<uint8_t> a = built_bytes(seq);
    // The cost matrix is computed on several threads: the bytes must not depend on their timing.
    // (Checked at full length only: a sanitizer run, MOTEX_TEST_SCALE < 1, builds each demo once.)
    if (test::scaled(1000) == 1000) {
        const bool same = a == built_bytes(seq);
        CHECK(same);
    }
    const auto tex = MotionTexture::from_bytes(a, name + ".mtex");
    REQUIRE(tex->frame_count() == seq.frame_count);
    CHECK(!tex->transitions().empty());
    Player p(tex, std::make_shared<MorphCache>(), 1);
    for (int i = 0; i < 4 * int(seq.frame_count); ++i) REQUIRE(p.next().index == uint64_t(i));
}

}   // namespace

TEST_CASE("build: demo flag builds (to the same bytes twice) and plays") { build_twice("flag", 120); }
TEST_CASE("build: demo tree builds (to the same bytes twice) and plays") { build_twice("tree", 90); }
TEST_CASE("build: demo collapse builds (to the same bytes twice) and plays") { build_twice("collapse", 53); }
TEST_CASE("build: demo performer builds (to the same bytes twice) and plays") { build_twice("performer", 175); }
TEST_CASE("build: demo drape builds (to the same bytes twice) and plays") { build_twice("drape", 90); }
