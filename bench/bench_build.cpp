// Whole-build timing: `build_texture` on synthetic clips of growing size and (when
// ../shared/data is present) on real animations, with the time of each stage. Prints a markdown
// table. The cost matrix alone, against its reference, is bench_cost_matrix.
//
//   bench_build [--threads N] [--sizes FRAMESxVERTICES,...] [--data DIR]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/offline/build.h"
#include "core/io/load_animation.h"

using namespace motex;

namespace {

// A cloth-like grid of w x w vertices, two triangles per quad, waving with travelling waves.
MeshSequence wavy_grid(uint32_t frames, uint32_t vertices) {
    MeshSequence s;
    const uint32_t w = std::max<uint32_t>(2, uint32_t(std::lround(std::sqrt(double(vertices)))));
    s.frame_count = frames;
    s.vertex_count = w * w;
    s.name = "wavy-grid";
    for (uint32_t y = 0; y + 1 < w; ++y)
        for (uint32_t x = 0; x + 1 < w; ++x) {
            uint32_t a = y * w + x;
            s.triangles.insert(s.triangles.end(), {a, a + 1, a + w, a + 1, a + w + 1, a + w});
        }
    s.positions.resize(size_t(frames) * s.vertex_count * 3);
    for (uint32_t f = 0; f < frames; ++f) {
        const float t = float(f);
        float* p = s.frame(f);
        for (uint32_t v = 0; v < s.vertex_count; ++v) {
            const float x = float(v % w) / float(w), y = float(v / w) / float(w);
            p[size_t(v) * 3 + 0] = x + 0.01f * std::sin(0.11f * t + 4.0f * y);
            p[size_t(v) * 3 + 1] = y + 0.01f * std::cos(0.07f * t + 3.0f * x);
            p[size_t(v) * 3 + 2] = x *
                (0.10f * std::sin(6.0f * x - 0.21f * t) + 0.05f * std::sin(9.0f * y - 0.13f * t + x) +
                 0.03f * std::sin(0.05f * t) * std::cos(5.0f * (x + y)));
        }
    }
    return s;
}

void row(const MeshSequence& seq, int threads) {
    BuildParams params;
    params.threads = threads;
    const auto t0 = std::chrono::steady_clock::now();
    MtexContents m = build_texture(seq, params);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& st = m.metadata["stats"];
    std::printf("| %s | %u | %u | %.2f | %.2f | %.2f | %.2f | %zu | %u |\n", seq.name.c_str(), seq.frame_count,
                seq.vertex_count, total, st["cost_matrix_seconds"].get<double>(),
                st["transition_seconds"].get<double>(), st["encode_seconds"].get<double>(), m.transitions.size(),
                st["candidates_planned"].get<uint32_t>());
    std::fflush(stdout);
}

}   // namespace

int main(int argc, char** argv) {
    int threads = 0;
    std::string sizes = "100x1000,1000x1000,1000x10000", data = "../shared/data";
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--threads" && i + 1 < argc)
            threads = std::atoi(argv[++i]);
        else if (a == "--sizes" && i + 1 < argc)
            sizes = argv[++i];
        else if (a == "--data" && i + 1 < argc)
            data = argv[++i];
        else {
            std::fprintf(stderr, "usage: bench_build [--threads N] [--sizes FxV,...] [--data DIR]\n");
            return 2;
        }
    }
    std::printf(
        "| clip | frames | vertices | build s | cost matrix s | transitions s | Draco encode s | transitions | "
        "candidates planned |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (size_t pos = 0; pos < sizes.size();) {
        size_t end = sizes.find(',', pos);
        std::string item = sizes.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
        pos = end == std::string::npos ? sizes.size() : end + 1;
        unsigned f = 0, v = 0;
        if (std::sscanf(item.c_str(), "%ux%u", &f, &v) != 2 || f < 2 || v < 1) {
            std::fprintf(stderr, "bench_build: bad size '%s' (FRAMESxVERTICES)\n", item.c_str());
            return 2;
        }
        row(wavy_grid(f, v), threads);
    }
    for (const char* name : {"horse-gallop", "pdance"}) {
        std::filesystem::path p = std::filesystem::path(data) / name;
        if (std::filesystem::exists(p)) row(load_animation(p.string(), {}), threads);
    }
    return 0;
}
