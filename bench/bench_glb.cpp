// bench_glb: GLB size and three.js GLTFLoader parse time (under Node, no browser) of
// `motex synth -o x.glb` output, for 300 / 2,000 / 20,000 played frames (seed 1).
//
//   bench_glb [DATA_DIR]     (default: $MOTEX_SHARED_DATA, else ../shared/data next to the
//                             source tree; pdance is skipped when absent)
//
// Clips: the demo flag and, when present, pdance. Columns:
//   per-frame targets: the writer before issue 12 (one morph target per output frame, dense STEP
//                      weights), removed since: its size as computed from its layout. Its measured
//                      sizes and parse times (BENCHMARKS.md) come from this bench at commit 8740e72,
//                      which still had it (written up to 2,000 frames).
//   weights:           core/io/gltf_weights_writer.h (source frames as targets, sparse LINEAR
//                      weights): with float normal targets (GlbOptions::float_normals, the layout
//                      before int8 normals), with int8 ones (the default), without normals; and
//                      the dense-weights size (int8 normals).
// Parse: median of 3 GLTFLoader.parse calls in one Node process (tests/node/three_glb.mjs; needs
// `npm ci` in tests/node). Reading the file is not counted.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/offline/build.h"
#include "core/tools/demo.h"
#include "core/io/gltf_weights_writer.h"
#include "core/io/load_animation.h"
#include "core/runtime/frame_terms.h"
#include "core/runtime/motion_texture.h"
#include "core/offline/mtex_file.h"
#include "core/runtime/player.h"

namespace fs = std::filesystem;
using namespace motex;

namespace {

// The source tree (tests/node): $MOTEX_SOURCE_DIR, else where this file was compiled from.
const fs::path kSource = std::getenv("MOTEX_SOURCE_DIR") ? fs::path(std::getenv("MOTEX_SOURCE_DIR"))
                                                         : fs::path(__FILE__).parent_path().parent_path();

std::string mb(double bytes) {
    char s[32];
    std::snprintf(s, sizeof s, "%.2f MB", bytes / 1e6);
    return s;
}

// Writes `bytes` and parses it with three.js under Node: median parse ms, or "n/a".
std::string three_parse(const std::vector<uint8_t>& bytes, const fs::path& tmp) {
    const fs::path f = tmp / "bench.glb";
    std::ofstream(f, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    const std::string cmd = "node --max-old-space-size=8192 '" + (kSource / "tests/node/three_glb.mjs").string() +
        "' '" + f.string() + "' --repeat 3 2>&1";
    std::string out;
    if (FILE* p = popen(cmd.c_str(), "r")) {
        char buf[4096];
        while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
        if (pclose(p) != 0) return "failed";
    }
    try {
        const auto j = nlohmann::json::parse(out.substr(0, out.find('\n')));
        char s[32];
        std::snprintf(s, sizeof s, "%.0f ms", double(j["parse_ms"]));
        return s;
    } catch (...) {
        return "n/a";
    }
}

// Size of the old per-frame-target GLB without building it (its layout: u32 indices, base,
// N - 1 targets, N times, N x (N - 1) dense weights, plus about 120 bytes of JSON per target).
double old_size(uint64_t n, uint64_t v, uint64_t tris) {
    return double(tris * 4 + v * 12 * n + n * 4 + n * (n - 1) * 4 + 120 * n);
}

void bench_clip(const std::string& label, const MeshSequence& seq, const fs::path& tmp) {
    auto tex = MotionTexture::from_bytes(serialize_mtex(build_texture(seq, BuildParams{})), seq.name);
    std::printf("\n#### %s: %u source frames x %u vertices\n\n", label.c_str(), tex->frame_count(),
                tex->vertex_count());
    std::printf(
        "| frames | per-frame targets (before issue 12) | float normals (before) | parse | int8 normals (after) | "
        "parse | no normals | parse | dense weights, int8 normals |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    for (uint32_t n : {300u, 2000u, 20000u}) {
        auto cache = std::make_shared<MorphCache>();
        Player player(tex, cache, 1);
        std::vector<FrameTerms> terms;
        for (uint32_t i = 0; i < n; ++i) {
            const PlayedFrame& p = player.next();
            terms.push_back(p.terms);
        }
        const std::string before = "~" + mb(old_size(n, tex->vertex_count(), tex->triangles().size()));
        GlbOptions as_float, no_normals, dense;
        as_float.float_normals = true;
        no_normals.normals = false;
        dense.sparse_weights = false;
        const auto floats = weights_glb(*tex, terms, as_float), with = weights_glb(*tex, terms),
                   without = weights_glb(*tex, terms, no_normals);
        const size_t dense_size = weights_glb(*tex, terms, dense).size();
        std::printf("| %u | %s | %s | %s | %s | %s | %s | %s | %s |\n", n, before.c_str(),
                    mb(double(floats.size())).c_str(), three_parse(floats, tmp).c_str(),
                    mb(double(with.size())).c_str(), three_parse(with, tmp).c_str(), mb(double(without.size())).c_str(),
                    three_parse(without, tmp).c_str(), mb(double(dense_size)).c_str());
        std::fflush(stdout);
    }
}

}   // namespace

int main(int argc, char** argv) {
    fs::path data = argc > 1               ? fs::path(argv[1])
        : std::getenv("MOTEX_SHARED_DATA") ? fs::path(std::getenv("MOTEX_SHARED_DATA"))
                                           : kSource / ".." / "shared" / "data";
    const fs::path tmp = fs::temp_directory_path() / ("bench_glb_" + std::to_string(::getpid()));
    fs::create_directories(tmp);
    std::printf("## GLB export: `build/bench/bench_glb`\n");
    bench_clip("demo flag", make_demo("flag"), tmp);
    if (fs::exists(data / "pdance"))
        bench_clip("pdance", load_animation((data / "pdance").string(), LoadOptions{}), tmp);
    else
        std::printf("\n(pdance skipped: %s not found)\n", (data / "pdance").string().c_str());
    fs::remove_all(tmp);
}
