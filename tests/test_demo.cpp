// The built-in procedural animations.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "core/tools/demo.h"
#include "core/format/error.h"

using namespace motex;

namespace {

double distance(const MeshSequence& s, uint32_t a, uint32_t b, uint32_t v) {
    double d = 0;
    for (int k = 0; k < 3; ++k) {
        const double x = double(s.frame(a)[3 * v + k]) - s.frame(b)[3 * v + k];
        d += x * x;
    }
    return std::sqrt(d);
}

// Root mean square vertex distance between frames a and b.
double rms_distance(const MeshSequence& s, uint32_t a, uint32_t b) {
    double sum = 0;
    for (uint32_t v = 0; v < s.vertex_count; ++v) sum += std::pow(distance(s, a, b, v), 2);
    return std::sqrt(sum / s.vertex_count);
}

double mean_step(const MeshSequence& s) {
    double sum = 0;
    for (uint32_t f = 0; f + 1 < s.frame_count; ++f) sum += rms_distance(s, f, f + 1);
    return sum / (s.frame_count - 1);
}

}   // namespace

TEST_CASE("demo names are listed and unknown ones rejected", "[demo]") {
    const char* const* names = demo_names();
    REQUIRE(names[0] != nullptr);
    CHECK(std::string(names[0]) == "flag");
    CHECK(std::string(names[1]) == "tree");
    CHECK(std::string(names[2]) == "collapse");
    CHECK(std::string(names[3]) == "performer");
    CHECK(std::string(names[4]) == "drape");
    CHECK(names[5] == nullptr);
    try {
        make_demo("sphere-pulse");
        FAIL("no UsageError");
    } catch (const UsageError& e) {
        CHECK_THAT(std::string(e.what()), Catch::Contains("flag") && Catch::Contains("tree"));
    }
}

TEST_CASE("demos are deterministic, valid and sized as documented", "[demo]") {
    struct Expect {
        const char* name;
        uint32_t frames, min_vertices, max_vertices;
    };
    for (const Expect& x : {Expect{"flag", 120, 900, 1100}, Expect{"tree", 90, 300, 2000}}) {
        INFO(x.name);
        const MeshSequence a = make_demo(x.name), b = make_demo(x.name);
        CHECK(a.name == x.name);
        CHECK(a.fps == 30);
        CHECK(a.frame_count == x.frames);
        CHECK(a.vertex_count >= x.min_vertices);
        CHECK(a.vertex_count <= x.max_vertices);
        CHECK_NOTHROW(validate(a, x.name));
        CHECK(a.triangles == b.triangles);
        REQUIRE(a.positions.size() == b.positions.size());
        CHECK(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * 4) == 0);
        for (size_t t = 0; t < a.triangles.size(); t += 3)
            CHECK((a.triangles[t] != a.triangles[t + 1] && a.triangles[t] != a.triangles[t + 2] &&
                   a.triangles[t + 1] != a.triangles[t + 2]));

        // Another length is the same motion, cut later.
        const MeshSequence longer = make_demo(x.name, 200);
        CHECK(longer.frame_count == 200);
        CHECK(std::memcmp(longer.positions.data(), a.positions.data(), a.positions.size() * 4) == 0);
    }
}

// The hard one-shots are timed relative to their length (--frames stretches the motion).
TEST_CASE("hard one-shot demos are deterministic, valid and sized as documented", "[demo]") {
    struct Expect {
        const char* name;
        uint32_t frames, min_vertices, max_vertices;
    };
    for (const Expect& x : {Expect{"collapse", 53, 3000, 10000}, Expect{"performer", 175, 5000, 10000},
                            Expect{"drape", 90, 3000, 10000}}) {
        INFO(x.name);
        const MeshSequence a = make_demo(x.name), b = make_demo(x.name);
        CHECK(a.frame_count == x.frames);
        CHECK(a.vertex_count >= x.min_vertices);
        CHECK(a.vertex_count <= x.max_vertices);
        CHECK_NOTHROW(validate(a, x.name));
        REQUIRE(a.positions.size() == b.positions.size());
        CHECK(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * 4) == 0);
        CHECK(make_demo(x.name, 120).frame_count == 120);
    }
}

TEST_CASE("demo motion is smooth and the clips are not loops", "[demo]") {
    for (const char* name : {"flag", "tree", "collapse", "performer", "drape"}) {
        INFO(name);
        const MeshSequence s = make_demo(name);
        const double diagonal = bounds(s).diagonal();
        // No vertex moves more than 3% of the bounding-box diagonal in a frame: no teleports.
        double largest = 0;
        for (uint32_t f = 0; f + 1 < s.frame_count; ++f)
            for (uint32_t v = 0; v < s.vertex_count; ++v) largest = std::max(largest, distance(s, f, f + 1, v));
        CHECK(largest < 0.03 * diagonal);
        const double step = mean_step(s);
        CHECK(step > 1e-3 * diagonal);   // it does move
        // The end is many steps away from the start: playing it on repeat would jump.
        CHECK(rms_distance(s, 0, s.frame_count - 1) > 5 * step);
    }
}

TEST_CASE("flag is pinned to its pole", "[demo]") {
    const MeshSequence s = make_demo("flag");
    uint32_t still = 0;
    for (uint32_t v = 0; v < s.vertex_count; ++v) {
        bool moves = false;
        for (uint32_t f = 1; f < s.frame_count && !moves; ++f) moves = distance(s, 0, f, v) > 0;
        still += !moves;
    }
    CHECK(still >= 24 + 16);   // the cloth's pole edge and the pole itself
}
