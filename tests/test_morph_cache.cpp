// The morph cache's bounds: what a texture or a cursor can make it hold or compute.
#include <catch2/catch.hpp>

#include <algorithm>
#include <thread>
#include <vector>

#include "core/runtime/morph_cache.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

std::vector<Transition> morphs(const MotionTexture& tex) {
    std::vector<Transition> out;
    for (const Transition& t : tex.transitions())
        if (t.steps > 1) out.push_back(t);
    return out;
}

}   // namespace

TEST_CASE("morph cache: an entry larger than the whole cache is refused, nothing is computed") {
    auto tex = test::demo_texture("tree");
    const auto ts = morphs(*tex);
    REQUIRE(!ts.empty());
    const size_t one = MorphCache::estimate_bytes(*tex, ts[0], false);
    MorphCache cache(one - 1);
    CHECK_THROWS_AS(cache.get(*tex, ts[0]), MorphTooLarge);
    CHECK(cache.entries() == 0);
    CHECK(cache.bytes() == 0);
    CHECK(cache.misses() == 0);
    MorphCache roomy(one);
    CHECK(roomy.get(*tex, ts[0])->encoded.size() == ts[0].steps - 1u);
}

TEST_CASE("morph cache: bytes stay within the bound, old entries are evicted first") {
    auto tex = test::demo_texture("tree");
    const auto ts = morphs(*tex);
    REQUIRE(ts.size() >= 4);
    size_t largest = 0;
    for (const Transition& t : ts) largest = std::max(largest, MorphCache::estimate_bytes(*tex, t, true));
    MorphCache cache(2 * largest);
    for (int round = 0; round < 2; ++round)
        for (const Transition& t : ts) {
            auto m = cache.get(*tex, t, true);
            CHECK(m->transition.same_path(t));
            CHECK(cache.bytes() <= 2 * largest);
        }
    CHECK(cache.entries() < ts.size());
}

TEST_CASE("morph cache: concurrent computations are bounded") {
    auto tex = test::demo_texture("tree");
    const auto ts = morphs(*tex);
    REQUIRE(ts.size() >= 4);
    MorphCache cache(size_t(1) << 30, 2, 600);
    std::vector<std::thread> threads;
    std::vector<size_t> got(ts.size(), 0);
    for (size_t i = 0; i < ts.size(); ++i)
        threads.emplace_back([&, i] { got[i] = cache.get(*tex, ts[i])->encoded.size(); });
    for (auto& t : threads) t.join();
    for (size_t i = 0; i < ts.size(); ++i) CHECK(got[i] == ts[i].steps - 1u);
    CHECK(cache.peak_computing() >= 1);
    CHECK(cache.peak_computing() <= 2);
    CHECK(cache.misses() == ts.size());
}
