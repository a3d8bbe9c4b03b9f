// Delta frames (core/format/grid_codec.h): the grid, its Draco payloads, the .mtex sections, and
// playback that reconstructs exactly across transitions and from any cursor.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "core/offline/build.h"
#include "core/tools/demo.h"
#include "core/format/grid_codec.h"
#include "core/runtime/player.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

std::vector<int32_t> quantized(const Grid& g, const float* p, uint32_t v) {
    std::vector<int32_t> q(size_t(v) * 3);
    g.quantize(p, v, q.data());
    return q;
}

}   // namespace

TEST_CASE("grid: every vertex is within max_error of its grid point") {
    const float lo[3] = {-1, 0, 2};
    const Grid g = grid_for(lo, 3.0, 5e-4);
    CHECK(g.max_error() == Approx(1.5e-3));
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.5f, 3.5f);
    std::vector<float> p(3000), back(3000);
    for (auto& x : p) x = u(rng);
    std::vector<int32_t> q(3000);
    g.quantize(p.data(), 1000, q.data());
    g.dequantize(q.data(), 1000, back.data());
    double worst = 0;
    for (size_t i = 0; i < 1000; ++i) {
        double d2 = 0;
        for (int c = 0; c < 3; ++c) d2 += std::pow(double(p[3 * i + c]) - back[3 * i + c], 2);
        worst = std::max(worst, std::sqrt(d2));
    }
    CHECK(worst <= g.max_error() * 1.0001);
    CHECK(worst > 0);   // it does quantize
}

TEST_CASE("grid: JSON round trip and malformed grids") {
    const float lo[3] = {0.125f, -3.5f, 7};
    const Grid g = grid_for(lo, 2.0, 1e-3);
    const Grid back = Grid::from_json(nlohmann::json::parse(g.to_json().dump()));
    CHECK(back.step == g.step);
    for (int c = 0; c < 3; ++c) CHECK(back.origin[c] == g.origin[c]);
    CHECK_THROWS_WITH(Grid::from_json({{"origin", {0, 0}}, {"step", 1}}), Catch::Contains("origin"));
    CHECK_THROWS_WITH(Grid::from_json({{"origin", {0, 0, 0}}, {"step", -1}}), Catch::Contains("positive"));
    CHECK_THROWS(Grid::from_json(nlohmann::json::array()));
    CHECK_THROWS(grid_for(lo, 1.0, 0.0));
}

TEST_CASE("grid: key and delta payloads decode to the exact integers") {
    std::mt19937 rng(11);
    std::uniform_int_distribution<int32_t> big(-100000, 100000), small(-40, 40);
    const uint32_t V = 777;
    std::vector<int32_t> a(V * 3), b(V * 3);
    for (auto& x : a) x = big(rng);
    for (size_t i = 0; i < b.size(); ++i) b[i] = a[i] + small(rng);
    const Grid g = grid_for(std::array<float, 3>{0, 0, 0}.data(), 1.0, 1e-3);

    auto key = encode_grid_frame(a.data(), V);
    auto delta = encode_grid_delta(a.data(), b.data(), V);
    CHECK(decode_grid_frame(key, V) == a);
    CHECK(delta.size() < key.size());   // small differences pack tighter

    GridReconstructor rec(g, V);
    CHECK_THROWS_WITH(rec.delta(delta), Catch::Contains("before any key"));
    rec.key(key);
    rec.delta(delta);
    CHECK(rec.grid_positions() == b);
    CHECK_THROWS_WITH(decode_grid_frame(key, V + 1), Catch::Contains("expected"));

    // A float (quantized) Draco frame is not a grid frame.
    std::vector<float> f(V * 3, 0.5f);
    CHECK_THROWS_WITH(decode_grid_frame(encode_frame(f.data(), V, DracoSettings{}), V), Catch::Contains("not grid"));
    CHECK_THROWS(decode_grid_frame(std::vector<uint8_t>{1, 2, 3}, V));
}

TEST_CASE("grid: a texture's keys and steps are its frames on the grid") {
    auto tex = test::demo_texture("flag");
    REQUIRE(tex->has_grid());
    const Grid& g = tex->grid();
    const uint32_t V = tex->vertex_count(), F = tex->frame_count();
    CHECK(g.max_error() <= 5e-4 * tex->metadata()["stats"]["diagonal"].get<double>() * 1.0001);
    for (uint32_t f = 0; f < F; ++f) {
        INFO("frame " << f);
        const auto q = quantized(g, tex->frame(f), V);
        REQUIRE(decode_grid_frame(tex->encoded_key(f), V) == q);
        if (f + 1 < F) {
            GridReconstructor rec(g, V);
            rec.key(tex->encoded_key(f));
            rec.delta(tex->encoded_step(f));
            REQUIRE(rec.grid_positions() == quantized(g, tex->frame(f + 1), V));
        } else {
            CHECK(tex->encoded_step(f).empty());
        }
    }
    CHECK_THROWS_AS(tex->encoded_key(F), std::out_of_range);

    BuildParams none;
    none.grid_error = 0;
    auto plain = test::demo_texture("flag", 0, none);
    CHECK_FALSE(plain->has_grid());
    CHECK_THROWS_AS(plain->encoded_key(0), std::logic_error);
    CHECK(plain->encoded_frame(0).size() > 0);
}

TEST_CASE("grid: playback reconstructs every frame exactly, through transitions and from any cursor") {
    for (const char* name : {"flag", "tree"}) {
        auto tex = test::demo_texture(name);
        auto cache = std::make_shared<MorphCache>();
        const uint32_t V = tex->vertex_count();
        Player p(tex, cache, 99);
        p.set_delta_frames(true);
        GridReconstructor rec(tex->grid(), V);
        std::vector<Cursor> cursors;
        std::vector<std::vector<int32_t>> truth;
        size_t synthesized = 0, cuts = 0;
        for (int i = 0; i < 1500; ++i) {
            cursors.push_back(p.cursor());
            if (i == 700) p.request_transition(tex->frame_count() / 3);   // on-demand, too
            const PlayedFrame& f = p.next();
            INFO(name << " index " << i << " source " << f.source_frame << " step " << f.step);
            REQUIRE(!f.grid_key.empty());
            if (i == 0) {
                CHECK(f.grid_delta.empty());
                rec.key(f.grid_key);
            } else {
                REQUIRE(!f.grid_delta.empty());
                rec.delta(f.grid_delta);
            }
            truth.push_back(quantized(tex->grid(), f.positions, V));
            REQUIRE(rec.grid_positions() == truth.back());
            REQUIRE(decode_grid_frame(f.grid_key, V) == truth.back());
            synthesized += f.source_frame == kNoFrame;
            cuts += f.transition_start && f.source_frame != kNoFrame;
        }
        CHECK(synthesized > 50);   // the walk went through transitions
        INFO(name << ": " << cuts << " cuts");

        // A resumed player starts with a key (no delta) and continues exactly.
        for (int at : {1, 137, 701, 702, 1201}) {
            Player r(tex, std::make_shared<MorphCache>(), cursors[size_t(at)]);
            r.set_delta_frames(true);
            GridReconstructor rr(tex->grid(), V);
            for (int i = at; i < std::min(at + 200, 1500); ++i) {
                const PlayedFrame& f = r.next();
                if (i == at) {
                    CHECK(f.grid_delta.empty());
                    rr.key(f.grid_key);
                } else {
                    rr.delta(f.grid_delta);
                }
                INFO(name << " resumed at " << at << ", index " << i);
                REQUIRE(rr.grid_positions() == truth[size_t(i)]);
            }
        }
    }
}

TEST_CASE("grid: transitions' delta frames are computed only for players that send them") {
    auto tex = test::demo_texture("flag");
    auto cache = std::make_shared<MorphCache>();
    Player plain(tex, cache, 5);
    std::vector<Transition> seen;
    for (int i = 0; i < 800; ++i) {
        const PlayedFrame& f = plain.next();
        CHECK(f.grid_key.empty());
        CHECK(f.grid_delta.empty());
        if (f.source_frame == kNoFrame && f.step == 1) seen.push_back(f.transition);
    }
    REQUIRE(!seen.empty());
    const size_t plain_bytes = cache->bytes();
    for (const Transition& t : seen) CHECK(cache->get(*tex, t)->grid() == nullptr);

    // The same walk with delta frames: the cached transitions gain them, and the cache counts them.
    Player delta(tex, cache, 5);
    delta.set_delta_frames(true);
    for (int i = 0; i < 800; ++i) delta.next();
    for (const Transition& t : seen) {
        auto m = cache->get(*tex, t);
        REQUIRE(m->grid() != nullptr);
        CHECK(m->grid()->keys.size() == t.steps - 1u);
        CHECK(m->grid()->deltas.size() == t.steps);
    }
    CHECK(cache->bytes() > plain_bytes);
}
