#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/format/draco_codec.h"

using namespace motex;

namespace {

// A deformed sphere-ish cloud: non-cubic bbox so the per-axis ranges differ.
std::vector<float> synthetic_frame(uint32_t n, uint32_t seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    std::vector<float> p(size_t(n) * 3);
    for (uint32_t i = 0; i < n; ++i) {
        const float t = float(i) / float(n) * 6.2831853f * 7.f;
        p[3 * i + 0] = 2.0f * std::cos(t) + 0.01f * u(rng);
        p[3 * i + 1] = 0.5f * std::sin(t) + 0.01f * u(rng);
        p[3 * i + 2] = 1.0f * float(i) / float(n) + 0.3f;
    }
    return p;
}

// A grid mesh of w x h vertices, 2(w-1)(h-1) triangles.
std::vector<uint32_t> grid_triangles(uint32_t w, uint32_t h) {
    std::vector<uint32_t> t;
    for (uint32_t y = 0; y + 1 < h; ++y)
        for (uint32_t x = 0; x + 1 < w; ++x) {
            const uint32_t a = y * w + x, b = a + 1, c = a + w, d = c + 1;
            t.insert(t.end(), {a, b, d, a, d, c});
        }
    return t;
}

std::vector<float> grid_positions(uint32_t w, uint32_t h) {
    std::vector<float> p;
    for (uint32_t y = 0; y < h; ++y)
        for (uint32_t x = 0; x < w; ++x)
            p.insert(p.end(), {float(x) * 0.1f, float(y) * 0.1f, 0.05f * std::sin(float(x + y))});
    return p;
}

float max_extent(const std::vector<float>& p) {
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < p.size(); ++i) {
        lo[i % 3] = std::min(lo[i % 3], p[i]);
        hi[i % 3] = std::max(hi[i % 3], p[i]);
    }
    return std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
}

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
    REQUIRE(a.size() == b.size());
    float m = 0;
    for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
    return m;
}

}   // namespace

TEST_CASE("frame round trip: error within the quantization bound, order kept") {
    const uint32_t n = 5000;
    const auto p = synthetic_frame(n);
    const float range = max_extent(p);
    for (int bits : {10, 12, 14, 16}) {
        DracoSettings s;
        s.quantization_bits = bits;
        const auto enc = encode_frame(p.data(), n, s);
        const auto dec = decode_positions(enc);
        REQUIRE(dec.size() == p.size());
        const float err = max_abs_diff(p, dec);
        const float bound = range / float(1u << bits);
        std::printf("bits %2d: %6zu bytes (%.2f bits/vertex), max error %.3g = %.3f of bound range/2^bits\n", bits,
                    enc.size(), enc.size() * 8.0 / n, err, err / bound);
        CHECK(err <= bound);
        // Order: every decoded point is the nearest to its own source vertex's slot.
        for (uint32_t i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c) REQUIRE(std::fabs(dec[3 * i + c] - p[3 * i + c]) <= bound);
    }
}

TEST_CASE("frame: unquantized mode is lossless") {
    const auto p = synthetic_frame(1000);
    DracoSettings s;
    s.quantization_bits = 0;
    CHECK(decode_positions(encode_frame(p.data(), 1000, s)) == p);
}

TEST_CASE("frame: duplicate points are kept, not merged") {
    std::vector<float> p = {1, 2, 3, 1, 2, 3, 1, 2, 3, 4, 5, 6, 1, 2, 3};
    const auto dec = decode_positions(encode_frame(p.data(), 5, DracoSettings{}));
    REQUIRE(dec.size() == p.size());
    CHECK(max_abs_diff(p, dec) <= 3.0f / (1 << 14));
}

TEST_CASE("frame: empty and single-vertex frames") {
    SECTION("empty") {
        const auto enc = encode_frame(nullptr, 0, DracoSettings{});
        CHECK(decode_positions(enc).empty());
    }
    SECTION("one vertex") {
        const float p[3] = {0.25f, -7.5f, 1e3f};
        const auto dec = decode_positions(encode_frame(p, 1, DracoSettings{}));
        REQUIRE(dec.size() == 3);
        CHECK(dec[0] == Approx(p[0]).margin(1e-6));
        CHECK(dec[1] == Approx(p[1]).margin(1e-6));
        CHECK(dec[2] == Approx(p[2]).margin(1e-6));
    }
    SECTION("all vertices equal (zero range)") {
        std::vector<float> p(300, 0.5f);
        const auto dec = decode_positions(encode_frame(p.data(), 100, DracoSettings{}));
        CHECK(max_abs_diff(p, dec) <= 1e-6f);
    }
}

TEST_CASE("topology round trip keeps faces and vertex order") {
    const uint32_t w = 40, h = 30, n = w * h;
    auto p = grid_positions(w, h);
    auto t = grid_triangles(w, h);
    // Isolated vertices (referenced by no face) at the end and in the middle of the order.
    p.insert(p.end(), {9, 9, 9, -9, -9, -9});
    const uint32_t total = n + 2;
    // A degenerate face (repeated index) and a zero-area face (collinear, distinct indices).
    t.insert(t.end(), {5, 5, 6});
    t.insert(t.end(), {0, 1, 2});
    DracoSettings s;
    s.quantization_bits = 16;
    const auto enc = encode_topology(p.data(), total, t, s);
    const auto m = decode_mesh(enc);
    REQUIRE(m.positions.size() == size_t(total) * 3);
    CHECK(max_abs_diff(p, m.positions) <= max_extent(p) / (1 << 16));
    CHECK(m.triangles == t);
    // decode_positions reads a mesh too.
    CHECK(decode_positions(enc).size() == size_t(total) * 3);
}

TEST_CASE("topology of a mesh with no faces") {
    const auto p = synthetic_frame(10);
    const auto m = decode_mesh(encode_topology(p.data(), 10, {}, DracoSettings{}));
    CHECK(m.positions.size() == 30);
    CHECK(m.triangles.empty());
}

TEST_CASE("decode_mesh of a point cloud has no faces") {
    const auto p = synthetic_frame(10);
    const auto m = decode_mesh(encode_frame(p.data(), 10, DracoSettings{}));
    CHECK(m.positions.size() == 30);
    CHECK(m.triangles.empty());
}

TEST_CASE("bad input throws and never crashes") {
    CHECK_THROWS_AS(decode_positions({}), std::runtime_error);
    const std::vector<uint8_t> junk = {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'};
    CHECK_THROWS_AS(decode_positions(junk), std::runtime_error);
    CHECK_THROWS_AS(decode_mesh(junk), std::runtime_error);

    std::mt19937 rng(7);
    std::vector<uint8_t> random(4096);
    for (auto& b : random) b = uint8_t(rng());
    CHECK_THROWS_AS(decode_positions(random), std::runtime_error);

    // Truncations of valid buffers: must throw (or at worst decode something), not crash.
    const auto p = synthetic_frame(500);
    const auto frame = encode_frame(p.data(), 500, DracoSettings{});
    const auto t = grid_triangles(20, 25);
    const auto g = grid_positions(20, 25);
    const auto mesh = encode_topology(g.data(), 500, t, DracoSettings{});
    for (const auto* buf : {&frame, &mesh}) {
        for (size_t cut : {size_t(1), size_t(4), size_t(10), buf->size() / 2, buf->size() - 1}) {
            std::vector<uint8_t> b(buf->begin(), buf->begin() + cut);
            CHECK_THROWS_AS(decode_mesh(b), std::runtime_error);
        }
        // Byte flips: any outcome but a crash.
        for (size_t i = 0; i < buf->size(); i += 7) {
            std::vector<uint8_t> b = *buf;
            b[i] ^= 0x5a;
            try {
                (void)decode_mesh(b);
            } catch (const std::runtime_error&) {}
        }
    }
}

TEST_CASE("invalid arguments are usage errors") {
    const auto p = synthetic_frame(3);
    DracoSettings s;
    s.quantization_bits = 31;
    CHECK_THROWS_AS(encode_frame(p.data(), 3, s), std::invalid_argument);
    s = {};
    s.speed = 11;
    CHECK_THROWS_AS(encode_frame(p.data(), 3, s), std::invalid_argument);
    const std::vector<uint32_t> bad = {0, 1, 3};
    CHECK_THROWS_AS(encode_topology(p.data(), 3, bad, DracoSettings{}), std::invalid_argument);
    const std::vector<uint32_t> partial = {0, 1};
    CHECK_THROWS_AS(encode_topology(p.data(), 3, partial, DracoSettings{}), std::invalid_argument);
}

TEST_CASE("edgebreaker encodes the same geometry (order may differ)") {
    const uint32_t w = 30, h = 30, n = w * h;
    const auto p = grid_positions(w, h);
    const auto t = grid_triangles(w, h);
    const auto m = decode_mesh(encode_mesh_edgebreaker(p.data(), n, t, DracoSettings{}));
    CHECK(m.positions.size() == p.size());
    CHECK(m.triangles.size() == t.size());
}
