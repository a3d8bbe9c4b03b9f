// Cost-matrix benchmark: optimized compute_cost_matrix against reference_cost_matrix on
// synthetic clips (a wavy grid, deterministic). Prints a markdown table.
//
//   bench_cost_matrix                     default run (~30-60 s): same-input comparison at
//                                         120 x 2000, then 1000 frames x 10000 vertices
//   bench_cost_matrix --frames N --vertices V [--threads T] [--ref-frames R]
//   bench_cost_matrix --sizes             grid 100/1000/3000 frames x 1k/10k/50k vertices
//
// The optimized kernel's instruction set is chosen at run time (core/offline/isa.h); MOTEX_ISA=
// scalar|avx2|avx512 caps it, and the implementation column names it. bench/isa_dispatch.sh
// compares a portable build (-DMOTEX_NATIVE=OFF, the Docker image's) with a -march=native one.
//
// Throughput unit: pair*vertex/s = frames^2 x vertices / seconds (all ordered pairs of the
// output matrix, whatever work the implementation actually skips). The reference is slow, so
// on big clips it is timed on the first R frames only (default 100); its pair*vertex/s is
// nearly independent of the clip size, and the ratio column compares rates.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "bench/markdown_table.h"
#include "core/offline/cost_matrix.h"

using namespace motex;
using namespace motex::bench;
using Clock = std::chrono::steady_clock;

namespace {

// A grid of about `vertices` vertices waving with travelling waves that never repeat exactly.
MeshSequence wavy_grid(uint32_t frames, uint32_t vertices) {
    MeshSequence s;
    s.frame_count = frames;
    s.vertex_count = vertices;
    s.name = "wavy-grid";
    s.positions.resize(size_t(frames) * vertices * 3);
    const uint32_t w = std::max<uint32_t>(1, uint32_t(std::ceil(std::sqrt(double(vertices)))));
    for (uint32_t f = 0; f < frames; ++f) {
        const float t = float(f);
        float* p = s.frame(f);
        for (uint32_t v = 0; v < vertices; ++v) {
            const float x = float(v % w) / float(w), y = float(v / w) / float(w);
            p[size_t(v) * 3 + 0] = x + 0.01f * std::sin(0.11f * t + 4.0f * y);
            p[size_t(v) * 3 + 1] = y + 0.01f * std::cos(0.07f * t + 3.0f * x);
            p[size_t(v) * 3 + 2] = 0.10f * std::sin(6.0f * x + 0.21f * t) + 0.05f * std::sin(9.0f * y - 0.13f * t + x) +
                0.03f * std::sin(0.05f * t) * std::cos(5.0f * (x + y));
        }
    }
    return s;
}

MeshSequence first_frames(const MeshSequence& s, uint32_t frames) {
    MeshSequence r;
    r.vertex_count = s.vertex_count;
    r.frame_count = std::min(frames, s.frame_count);
    r.positions.assign(s.positions.begin(),
                       s.positions.begin() + ptrdiff_t(size_t(r.frame_count) * s.floats_per_frame()));
    return r;
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU seconds of the whole process (all threads): shows how much of a wall time was ours on a
// shared machine.
double cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double pair_vertices(uint32_t frames, uint32_t vertices) { return double(frames) * frames * vertices; }

struct Row {
    uint32_t frames, vertices;
    std::string impl;
    int threads;
    double seconds, rate;
    std::string ratio, note;
    double cpu = -1;
};

std::vector<Row> rows;

void print_rows() {
    std::printf("\n");
    print_table_head({"frames", "vertices", "implementation", "threads", "seconds", "cpu s", "pair·vertex/s",
                      "optimized/reference", "note"},
                     "rrlrrrrrl");
    for (const Row& r : rows)
        print_table_row({std::to_string(r.frames), std::to_string(r.vertices), r.impl, std::to_string(r.threads),
                         r.seconds >= 0 ? cell("%.3f", r.seconds) : "-", r.cpu >= 0 ? cell("%.3f", r.cpu) : "-",
                         r.rate > 0 ? cell("%.3g", r.rate) : "-", r.ratio, r.note});
}

// Optimized on the whole clip. Returns the rate.
double run_optimized(const MeshSequence& s, int threads, const std::string& note = "") {
    const double c0 = cpu_seconds();
    const auto t0 = Clock::now();
    const CostMatrix m = compute_cost_matrix(s, CostParams{}, threads);
    const double sec = seconds_since(t0);
    const double cpu = cpu_seconds() - c0;
    const double rate = pair_vertices(s.frame_count, s.vertex_count) / sec;
    const int shown = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
    rows.push_back({s.frame_count, s.vertex_count, std::string("optimized (") + to_string(best_isa()) + ")", shown, sec,
                    rate, "", note, cpu});
    if (m.values.size() != size_t(m.n) * m.n) std::abort();
    return rate;
}

// Reference on the first `ref_frames` frames. Returns the rate.
double run_reference(const MeshSequence& s, uint32_t ref_frames) {
    const MeshSequence sub = ref_frames < s.frame_count ? first_frames(s, ref_frames) : MeshSequence{};
    const MeshSequence& clip = ref_frames < s.frame_count ? sub : s;
    const double c0 = cpu_seconds();
    const auto t0 = Clock::now();
    const CostMatrix m = reference_cost_matrix(clip, CostParams{});
    const double sec = seconds_since(t0);
    const double cpu = cpu_seconds() - c0;
    const double rate = pair_vertices(clip.frame_count, clip.vertex_count) / sec;
    std::string note = clip.frame_count < s.frame_count
        ? "timed on the first " + std::to_string(clip.frame_count) + " frames; rate compared"
        : "";
    rows.push_back({s.frame_count, s.vertex_count, "reference", 1, sec, rate, "1.0", note, cpu});
    if (m.values.size() != size_t(m.n) * m.n) std::abort();
    return rate;
}

// Largest relative difference between the implementations (sanity check of the run).
double max_rel_diff(const MeshSequence& s) {
    const CostMatrix a = compute_cost_matrix(s, CostParams{});
    const CostMatrix b = reference_cost_matrix(s, CostParams{});
    double worst = 0;
    for (size_t k = 0; k < a.values.size(); ++k)
        worst = std::max(worst, std::abs(double(a.values[k]) - b.values[k]) / (std::abs(double(b.values[k])) + 1e-6));
    return worst;
}

void compare(uint32_t frames, uint32_t vertices, int threads, uint32_t ref_frames) {
    const MeshSequence s = wavy_grid(frames, vertices);
    const double ref = run_reference(s, ref_frames);
    if (threads != 1) {
        const double r1 = run_optimized(s, 1);
        rows.back().ratio = cell("%.1f", r1 / ref);
    }
    const double r = run_optimized(s, threads);
    rows.back().ratio = cell("%.1f", r / ref);
}

int usage() {
    std::fprintf(stderr,
                 "usage: bench_cost_matrix [--frames N --vertices V] [--threads T] [--ref-frames R] [--sizes]\n");
    return 2;
}

}   // namespace

int main(int argc, char** argv) {
    uint32_t frames = 0, vertices = 0, ref_frames = 100;
    int threads = 0;
    bool sizes = false;
    for (int a = 1; a < argc; ++a) {
        auto value = [&]() -> long {
            if (a + 1 >= argc) std::exit(usage());
            return std::strtol(argv[++a], nullptr, 10);
        };
        if (!std::strcmp(argv[a], "--frames"))
            frames = uint32_t(value());
        else if (!std::strcmp(argv[a], "--vertices"))
            vertices = uint32_t(value());
        else if (!std::strcmp(argv[a], "--threads"))
            threads = int(value());
        else if (!std::strcmp(argv[a], "--ref-frames"))
            ref_frames = uint32_t(std::max(2L, value()));
        else if (!std::strcmp(argv[a], "--sizes"))
            sizes = true;
        else
            return usage();
    }
    const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    std::printf("# cost matrix benchmark (%u hardware threads)\n", hw);
    std::printf(
        "Synthetic wavy grid. pair·vertex/s = frames² × vertices / seconds (all ordered pairs; the\n"
        "optimized code computes i<j only). The reference is single-threaded and timed on at most the\n"
        "first %u frames of big clips: its rate barely depends on the clip size, so ratios compare rates.\n",
        ref_frames);
    if (std::filesystem::exists("../shared/data/horse-gallop") ||
        std::filesystem::exists("/work/shared/data/horse-gallop"))
        std::printf(
            "(../shared/data/horse-gallop exists but there is no loader in this benchmark yet: real data skipped.)\n");
    std::fflush(stdout);

    if (frames || vertices) {
        if (!frames || !vertices) return usage();
        compare(frames, vertices, threads, ref_frames);
        print_rows();
        return 0;
    }

    if (!sizes) {
        // Same input for both implementations: the ratio is measured head to head.
        const MeshSequence small = wavy_grid(120, 2000);
        std::printf("max relative difference optimized vs reference at 120 x 2000: %.2e\n", max_rel_diff(small));
        compare(120, 2000, threads, 120);
        // The acceptance size: 1000 frames x 10000 vertices, wall time < 10 s.
        compare(1000, 10000, threads, ref_frames);
        rows.back().note = rows.back().seconds < 10.0 ? "target < 10 s: met" : "target < 10 s: MISSED";
        print_rows();
        return 0;
    }

    // --sizes: the grid. Reference on the first ref_frames frames (up to 10k vertices; for 50k
    // it would take a while, its rate is the same: the ratio uses the last reference rate).
    // Optimized skipped when the estimate from the previous size's rate is > 120 s.
    double rate_estimate = 0;   // optimized pair*vertex/s, from the previous run
    double ref_rate = 0;
    for (uint32_t n : {100u, 1000u, 3000u})
        for (uint32_t v : {1000u, 10000u, 50000u}) {
            const double work = pair_vertices(n, v);
            const double est = rate_estimate > 0 ? work / rate_estimate : 0;
            // Memory: the sequence (12 B per vertex and frame) + tile accumulators (16 B per pair)
            // + two phase buffers (>= 2 x 9 KB per frame); the optimized code never copies the clip.
            const double gib = (double(n) * v * 12 + double(n) * n * 16 + double(n) * 18432) / double(1u << 30);
            if (est > 120.0) {
                rows.push_back({n, v, "optimized", int(hw), -1, 0, "-",
                                cell("skipped: estimated %.0f s", est) + cell(" (> 120 s), would use %.1f GiB", gib),
                                -1});
                print_rows();
                continue;
            }
            const MeshSequence s = wavy_grid(n, v);
            if (v <= 10000) ref_rate = run_reference(s, std::min(n, ref_frames));
            const double r = run_optimized(s, threads, cell("%.2f GiB in use", gib));
            if (ref_rate > 0) rows.back().ratio = cell("%.1f", r / ref_rate);
            rate_estimate = r;
            print_rows();
        }
    return 0;
}
