// Cost matrix: the optimized implementation against the reference oracle, and the
// properties of the definition in core/offline/cost_matrix.h.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/offline/cost_matrix.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

// Random-ish animation: vertices oscillating with their own amplitude, frequency and phase,
// some static, some jittering, some on a common drift.
MeshSequence random_sequence(uint32_t frames, uint32_t vertices, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
    MeshSequence s;
    s.frame_count = frames;
    s.vertex_count = vertices;
    s.name = "random-" + std::to_string(seed);
    s.positions.resize(size_t(frames) * vertices * 3);
    struct V {
        float base[3], amp[3], freq, phase, jitter;
        bool still;
    };
    std::vector<V> vs(vertices);
    for (auto& v : vs) {
        for (int k = 0; k < 3; ++k) {
            v.base[k] = uni(rng) * 2.0f;
            v.amp[k] = uni(rng) * 0.5f;
        }
        v.freq = 0.2f + 0.3f * (uni(rng) + 1.0f);
        v.phase = uni(rng) * 3.14159f;
        v.jitter = uni(rng) > 0.6f ? 0.05f : 0.0f;
        v.still = uni(rng) > 0.8f;
    }
    for (uint32_t f = 0; f < frames; ++f)
        for (uint32_t i = 0; i < vertices; ++i) {
            const V& v = vs[i];
            for (int k = 0; k < 3; ++k) {
                float x = v.base[k];
                if (!v.still) x += v.amp[k] * std::sin(v.freq * float(f) + v.phase + float(k)) + 0.02f * float(f);
                x += v.jitter * uni(rng);
                s.frame(f)[size_t(i) * 3 + k] = x;
            }
        }
    return s;
}

// Rigid translation along `dir` by `speed` per frame.
MeshSequence translation(uint32_t frames, uint32_t vertices, float speed) {
    MeshSequence s;
    s.frame_count = frames;
    s.vertex_count = vertices;
    s.positions.resize(size_t(frames) * vertices * 3);
    for (uint32_t f = 0; f < frames; ++f)
        for (uint32_t v = 0; v < vertices; ++v) {
            float* p = s.frame(f) + size_t(v) * 3;
            p[0] = float(v % 7) + float(f) * speed;
            p[1] = float(v / 7);
            p[2] = float(v % 3) * 0.5f;
        }
    return s;
}

bool close(float a, float b, double rel = 1e-4, double abs = 1e-6) {
    return std::abs(double(a) - double(b)) <= rel * std::abs(double(b)) + abs;
}

// Compares compute_cost_matrix with the reference; mismatching pairs are only allowed when
// the reference's reversal share is within 1e-6 of the threshold.
void check_against_reference(const MeshSequence& seq, const CostParams& params, int threads,
                             std::optional<Isa> isa = std::nullopt) {
    INFO("frames " << seq.frame_count << ", vertices " << seq.vertex_count << ", threads " << threads << ", isa "
                   << to_string(isa.value_or(best_isa())));
    const CostMatrix opt = isa ? detail::compute_cost_matrix(seq, params, threads, {}, size_t(8) << 20, *isa)
                               : compute_cost_matrix(seq, params, threads);
    const CostMatrix ref = reference_cost_matrix(seq, params);
    REQUIRE(opt.n == seq.frame_count);
    REQUIRE(ref.n == seq.frame_count);
    REQUIRE(opt.values.size() == size_t(opt.n) * opt.n);
    const Kinematics k = kinematics(seq);
    size_t mismatches = 0, boundary = 0;
    for (uint32_t i = 0; i < opt.n; ++i)
        for (uint32_t j = 0; j < opt.n; ++j) {
            if (i == j) {
                REQUIRE(opt(i, j) == 0.0f);
                REQUIRE(ref(i, j) == 0.0f);
                continue;
            }
            REQUIRE(std::isfinite(opt(i, j)));
            if (close(opt(i, j), ref(i, j))) continue;
            const CostTerms t = reference_cost_terms(seq, k, params, i, j);
            if (std::abs(t.reversal - double(params.reversal_share)) < 1e-6) {
                ++boundary;
                continue;
            }
            ++mismatches;
            if (mismatches <= 5)
                UNSCOPED_INFO("pair (" << i << ", " << j << "): optimized " << opt(i, j) << ", reference " << ref(i, j)
                                       << " (P " << t.position << " U " << t.velocity << " A " << t.acceleration
                                       << " R " << t.reversal << ")");
        }
    CHECK(mismatches == 0);
    CHECK(boundary <= 2);
}

}   // namespace

TEST_CASE("kinematics follow the definition", "[cost]") {
    MeshSequence s;
    s.frame_count = 4;
    s.vertex_count = 1;
    s.positions = {0, 0, 0, 1, 0, 0, 3, 0, 0, 6, 1, 0};
    const Kinematics k = kinematics(s);
    REQUIRE(k.frame_count == 4);
    REQUIRE(k.vertex_count == 1);
    // Velocities: one-sided, central, central, one-sided.
    CHECK(k.velocity[0] == 1.0f);
    CHECK(k.velocity[3] == 1.5f);
    CHECK(k.velocity[6] == 2.5f);
    CHECK(k.velocity[7] == 0.5f);
    CHECK(k.velocity[9] == 3.0f);
    CHECK(k.velocity[10] == 1.0f);
    // Accelerations: a1 = 1, a2 = (1, 1); ends copied.
    CHECK(k.acceleration[0] == 1.0f);
    CHECK(k.acceleration[3] == 1.0f);
    CHECK(k.acceleration[6] == 1.0f);
    CHECK(k.acceleration[7] == 1.0f);
    CHECK(k.acceleration[9] == 1.0f);
    CHECK(k.acceleration[10] == 1.0f);
    // step = sqrt((1 + 4 + 10) / 3)
    CHECK(k.step == Approx(std::sqrt(15.0 / 3.0)));
    CHECK(kinematic_step(s) == k.step);

    MeshSequence two = s;
    two.frame_count = 2;
    two.positions.resize(6);
    const Kinematics k2 = kinematics(two);
    CHECK(k2.velocity[0] == 1.0f);
    CHECK(k2.velocity[3] == 1.0f);
    for (float a : k2.acceleration) CHECK(a == 0.0f);

    MeshSequence still = s;
    for (uint32_t f = 0; f < 4; ++f) std::copy(s.frame(3), s.frame(3) + 3, still.frame(f));
    CHECK(kinematics(still).step == 1.0f);   // zero-size bounds: falls back to 1
    still.vertex_count = 2;
    still.positions.clear();
    for (uint32_t f = 0; f < 4; ++f) still.positions.insert(still.positions.end(), {0, 0, 0, 3, 4, 0});
    CHECK(kinematics(still).step == Approx(5e-6));
}

TEST_CASE("optimized cost matrix matches the reference", "[cost]") {
    struct Case {
        uint32_t frames, vertices;
    };
    const Case cases[] = {{2, 1}, {2, 7}, {3, 5}, {3, 33}, {17, 1}, {17, 100}, {17, 257}, {40, 301}};
    CostParams params;
    uint32_t seed = 1;
    for (const Case& c : cases) {
        const MeshSequence seq = random_sequence(c.frames, c.vertices, seed++);
        for (int threads : {1, 2}) check_against_reference(seq, params, threads);
    }
    SECTION("every kernel this CPU runs (run-time dispatch), not only the widest") {
        const MeshSequence seq = random_sequence(70, 600, 99);
        int ran = 0;
        for (Isa isa : {Isa::Scalar, Isa::Avx2, Isa::Avx512})
            if (isa_supported(isa)) {
                check_against_reference(seq, params, 2, isa);
                ++ran;
            }
        CHECK(ran >= 1);
    }
    SECTION("several tiles and vertex chunks") {
        const MeshSequence seq = random_sequence(70, 600, 99);
        check_against_reference(seq, params, 2);
        check_against_reference(seq, params, 3);
    }
    SECTION("several phases (one 256-vertex chunk each), partial last chunk") {
        const MeshSequence seq = random_sequence(45, 700, 21);
        const CostMatrix ref = reference_cost_matrix(seq, params);
        for (int threads : {1, 2}) {
            const CostMatrix a = detail::compute_cost_matrix(seq, params, threads, {}, 1, best_isa());
            const CostMatrix b = compute_cost_matrix(seq, params, threads);
            for (size_t k = 0; k < a.values.size(); ++k) {
                REQUIRE(close(a.values[k], ref.values[k]));
                REQUIRE(close(a.values[k], b.values[k], 1e-5, 1e-6));
            }
        }
    }
    SECTION("other weights and thresholds") {
        CostParams p;
        p.position_weight = 0.5f;
        p.velocity_weight = 2.0f;
        p.acceleration_weight = 3.0f;
        p.reversal_weight = 10.0f;
        p.reversal_share = 0.05f;
        p.moving_threshold = 0.5f;
        const MeshSequence seq = random_sequence(33, 77, 7);
        check_against_reference(seq, p, 1);
        check_against_reference(seq, p, 2);
        p.moving_threshold = 0.0f;
        p.reversal_share = 0.0f;
        check_against_reference(seq, p, 2);
    }
}

TEST_CASE("diagonal is zero and P, U, A are symmetric", "[cost]") {
    const MeshSequence seq = random_sequence(37, 123, 5);
    CostParams p;
    p.reversal_weight = 0.0f;
    for (int threads : {1, 2}) {
        const CostMatrix m = compute_cost_matrix(seq, p, threads);
        for (uint32_t i = 0; i < m.n; ++i) {
            CHECK(m(i, i) == 0.0f);
            for (uint32_t j = 0; j < m.n; ++j) REQUIRE(m(i, j) == m(j, i));
        }
    }
    // With the reversal term on, the matrix differs from its transpose only by reversal penalties.
    const CostMatrix m = compute_cost_matrix(seq, CostParams{}, 2);
    const CostMatrix s = compute_cost_matrix(seq, p, 2);
    for (uint32_t i = 0; i < m.n; ++i)
        for (uint32_t j = 0; j < m.n; ++j) {
            const float extra = m(i, j) - s(i, j);
            REQUIRE(extra >= -1e-5f);
            if (extra > 1e-5f) REQUIRE(extra >= 4.0f * 0.2f - 1e-4f);
        }
}

TEST_CASE("cost is invariant to the scale of the mesh", "[cost]") {
    const MeshSequence seq = random_sequence(25, 90, 11);
    MeshSequence big = seq;
    for (float& x : big.positions) x *= 1000.0f;
    const CostMatrix a = compute_cost_matrix(seq, CostParams{}, 2);
    const CostMatrix b = compute_cost_matrix(big, CostParams{}, 2);
    REQUIRE(kinematics(big).step == Approx(kinematics(seq).step * 1000.0f).epsilon(1e-5));
    for (uint32_t i = 0; i < a.n; ++i)
        for (uint32_t j = 0; j < a.n; ++j) REQUIRE(close(b(i, j), a(i, j), 1e-4, 1e-5));
}

TEST_CASE("cost is invariant to the speed of the motion", "[cost]") {
    // A rigid translation: P(i, j) = (i - j)^2 in steps, whatever the speed; no velocity or
    // acceleration term; going back in time (j < i) reverses every vertex.
    for (float speed : {0.25f, 1.0f, 4.0f}) {
        const MeshSequence seq = translation(12, 20, speed);
        const CostMatrix m = compute_cost_matrix(seq, CostParams{}, 2);
        const CostMatrix r = reference_cost_matrix(seq, CostParams{});
        for (uint32_t i = 0; i < m.n; ++i)
            for (uint32_t j = 0; j < m.n; ++j) {
                const double d = double(i) - double(j);
                const double expect = i == j ? 0.0 : d * d + (j < i ? 4.0 : 0.0);
                INFO("speed " << speed << " pair " << i << ", " << j);
                REQUIRE(m(i, j) == Approx(expect).margin(1e-5));
                REQUIRE(r(i, j) == Approx(expect).margin(1e-5));
            }
    }
    // A smooth non-rigid motion sampled at two speeds: adjacent frames cost about one step.
    for (int stride : {1, 3}) {
        MeshSequence s;
        s.vertex_count = 50;
        s.frame_count = 40;
        for (uint32_t f = 0; f < s.frame_count; ++f)
            for (uint32_t v = 0; v < s.vertex_count; ++v) {
                const float t = 0.02f * float(f * stride);
                s.positions.insert(s.positions.end(), {float(v) * 0.1f + t, std::sin(t + 0.1f * float(v)), 0.0f});
            }
        const CostMatrix m = compute_cost_matrix(s, CostParams{}, 1);
        double mean_adjacent = 0;
        for (uint32_t i = 0; i + 1 < m.n; ++i) mean_adjacent += m(i, i + 1);
        mean_adjacent /= double(m.n - 1);
        INFO("stride " << stride);
        CHECK(mean_adjacent == Approx(1.0).epsilon(0.05));
    }
}

TEST_CASE("reversal penalty triggers when frame j is displaced against the motion", "[cost]") {
    // Ten vertices translating +x one unit per frame. In frame 4, `back` vertices sit behind
    // their frame-1 position, one sits exactly on it (does not count: it barely moves), the rest
    // are where they should be. v_1 does not depend on frame 4.
    auto make = [](int back) {
        MeshSequence s = translation(7, 10, 1.0f);
        for (int v = 0; v < back; ++v) s.frame(4)[v * 3] = s.frame(1)[v * 3] - 1.0f;
        s.frame(4)[9 * 3] = s.frame(1)[9 * 3];
        return s;
    };
    CostParams params;
    for (int back : {1, 2, 3, 5}) {
        const MeshSequence s = make(back);
        const Kinematics k = kinematics(s);
        const CostTerms t = reference_cost_terms(s, k, params, 1, 4);
        INFO("back " << back);
        CHECK(t.moving == 10);
        CHECK(t.against == uint32_t(back));
        CHECK(t.reversal == Approx(back / 10.0));
        CHECK(t.reversal_applied == (back / 10.0 > 0.2));
        const double base = t.position + t.velocity + t.acceleration;
        CHECK(t.total == Approx(base + (t.reversal_applied ? 4.0 * t.reversal : 0.0)));
        const CostMatrix m = compute_cost_matrix(s, params, 2);
        CHECK(m(1, 4) == Approx(t.total).epsilon(1e-5));
        const CostMatrix r = reference_cost_matrix(s, params);
        CHECK(r(1, 4) == Approx(t.total).epsilon(1e-6));
    }
    // No vertex moving at i: no reversal.
    MeshSequence s = translation(5, 4, 1.0f);
    for (uint32_t f = 1; f < 3; ++f)
        std::copy(s.frame(1), s.frame(1) + 12, s.frame(f == 1 ? 0 : 2));   // frames 0..2 identical
    const CostTerms t = reference_cost_terms(s, kinematics(s), params, 1, 4);
    CHECK(t.moving == 0);
    CHECK(t.reversal == 0.0);
}

TEST_CASE("progress is reported and cancellation stops the computation", "[cost]") {
    const MeshSequence seq = random_sequence(100, 40, 3);   // 4 x 4 blocks: 10 tiles
    const double total = 100.0 * 99.0 / 2.0;
    for (int threads : {1, 2}) {
        std::mutex mu;
        std::vector<double> done;
        bool stage_ok = true, total_ok = true;
        const CostMatrix m =
            compute_cost_matrix(seq, CostParams{}, threads, [&](std::string_view stage, double d, double t) {
                std::lock_guard<std::mutex> lock(mu);
                stage_ok = stage_ok && stage == "cost matrix";
                total_ok = total_ok && t == total;
                done.push_back(d);
                return true;
            });
        CHECK(stage_ok);
        CHECK(total_ok);
        REQUIRE(done.size() >= 3);
        CHECK(done.front() == 0.0);
        CHECK(done.back() == total);
        CHECK(std::is_sorted(done.begin(), done.end()));
        CHECK(m.n == 100);
    }
    for (int threads : {1, 2}) {
        std::atomic<int> calls{0};
        CHECK_THROWS_AS(compute_cost_matrix(seq, CostParams{}, threads,
                                            [&](std::string_view, double, double) { return ++calls < 3; }),
                        Cancelled);
        CHECK(calls.load() == 3);   // calls are serialized and stop at the first refusal
    }
    CHECK_THROWS_AS(compute_cost_matrix(seq, CostParams{}, 2, [](std::string_view, double, double) { return false; }),
                    Cancelled);
    // An exception thrown by the callback reaches the caller.
    CHECK_THROWS_AS(compute_cost_matrix(seq, CostParams{}, 2,
                                        [](std::string_view, double d, double) -> bool {
                                            if (d > 0) throw std::runtime_error("boom");
                                            return true;
                                        }),
                    std::runtime_error);
}

TEST_CASE("degenerate sequences", "[cost]") {
    MeshSequence still = random_sequence(5, 9, 4);
    for (uint32_t f = 1; f < 5; ++f) std::copy(still.frame(0), still.frame(0) + 27, still.frame(f));
    const CostMatrix m = compute_cost_matrix(still, CostParams{}, 2);
    for (float c : m.values) CHECK(c == 0.0f);
    const CostMatrix r = reference_cost_matrix(still, CostParams{});
    for (float c : r.values) CHECK(c == 0.0f);

    MeshSequence one = random_sequence(1, 9, 4);
    const CostMatrix m1 = compute_cost_matrix(one, CostParams{});
    REQUIRE(m1.n == 1);
    CHECK(m1.values == std::vector<float>{0.0f});

    MeshSequence bad = random_sequence(3, 9, 4);
    bad.positions.pop_back();
    CHECK_THROWS(compute_cost_matrix(bad, CostParams{}));
}

TEST_CASE("instruction sets: names round-trip, scalar always runs, MOTEX_ISA caps the choice", "[cost]") {
    for (Isa isa : {Isa::Scalar, Isa::Avx2, Isa::Avx512}) REQUIRE(parse_isa(to_string(isa)) == isa);
    CHECK_FALSE(parse_isa("sse9"));
    CHECK(isa_supported(Isa::Scalar));
    CHECK(isa_supported(best_isa()));
    // The cap is read once per process: separate runs of the CLI check it (and a bad value).
    const std::string motex = test::binary("motex").string();
    const test::TempDir dir("isa");
    const std::string d = dir.path.string();
    REQUIRE(test::run(motex + " demo flag -o " + d + "/flag").status == 0);
    CHECK(test::run("MOTEX_ISA=scalar " + motex + " build " + d + "/flag -o " + d + "/s.mtex").status == 0);
    CHECK(test::run(motex + " build " + d + "/flag -o " + d + "/w.mtex").status == 0);
    const auto bad = test::run("MOTEX_ISA=sse9 " + motex + " build " + d + "/flag -o " + d + "/b.mtex");
    CHECK(bad.status == 1);
    CHECK_THAT(bad.output, Catch::Contains("MOTEX_ISA=sse9: expected scalar, avx2 or avx512"));
}
