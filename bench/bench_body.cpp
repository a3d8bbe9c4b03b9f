// bench_body: the CPU motexd spends making one frames?n=N body for a new seed (what every
// distinct-seed request of bench_serving.sh pays before the kernel's send), in its parts:
// the measuring pass (the Content-Length) and the pass that builds the bytes (bodies over 4,096
// frames), the recording pass that replaces both up to 4,096 (server/recorded_body.h), and, as
// the baseline in the same run, one memcpy of the same number of bytes. No sockets: the send is
// the kernel's.
//
//   bench_body [--n 300] [--bodies 2000] [--texture flag|tree] [--encoding draco|delta|weights]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/markdown_table.h"
#include "core/runtime/morph_cache.h"
#include "core/runtime/motion_texture.h"
#include "core/runtime/player.h"
#include "server/body_source.h"
#include "server/frames_response.h"
#include "server/library.h"
#include "server/metrics.h"
#include "server/recorded_body.h"
#include "server/streaming.h"

using namespace motex;
using namespace motex::server;
using clock_type = std::chrono::steady_clock;

namespace {

// The plan motexd plays for frames?n=N&seed=S (server/frames_response.h).
std::shared_ptr<StreamPlan> plan_for(std::shared_ptr<const MotionTexture> tex, std::shared_ptr<MorphCache> cache,
                                     uint64_t seed, uint64_t n, proto::FrameEncoding encoding) {
    return frames_plan(std::make_shared<Player>(tex, cache, seed), R"({"bench":true})", n, encoding);
}

double us_since(clock_type::time_point t0, int bodies) {
    return std::chrono::duration<double, std::micro>(clock_type::now() - t0).count() / bodies;
}

}   // namespace

int main(int argc, char** argv) {
    uint64_t n = 300;
    int bodies = 2000;
    std::string texture = "flag", encoding_name = "draco";
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--n")
            n = std::stoull(argv[i + 1]);
        else if (a == "--bodies")
            bodies = std::stoi(argv[i + 1]);
        else if (a == "--texture")
            texture = argv[i + 1];
        else if (a == "--encoding")
            encoding_name = argv[i + 1];
        else {
            std::fprintf(stderr, "bench_body: unknown option %s\n", a.c_str());
            return 2;
        }
    }
    const auto encoding = proto::parse_encoding(encoding_name);
    if (!encoding) {
        std::fprintf(stderr, "bench_body: --encoding draco|delta|weights\n");
        return 2;
    }
    const auto dir = std::filesystem::temp_directory_path() / "motex-bench-body";
    std::filesystem::create_directories(dir);
    ensure_demo_textures(dir, [](const std::string&) {});
    auto tex = MotionTexture::open((dir / (texture + ".mtex")).string());
    auto cache = std::make_shared<MorphCache>();
    Metrics metrics;

    // Warm the morph cache as a running daemon has it (every transition computed once).
    for (int s = 0; s < 200; ++s) (void)measure_stream(*plan_for(tex, cache, 1'000'000 + s, n, *encoding));

    uint64_t bytes = 0;
    auto t0 = clock_type::now();
    for (int s = 0; s < bodies; ++s) bytes += measure_stream(*plan_for(tex, cache, 1000 + s, n, *encoding));
    const double measure_us = us_since(t0, bodies);

    uint64_t built = 0;
    t0 = clock_type::now();
    for (int s = 0; s < bodies; ++s) {
        auto body = played_body(plan_for(tex, cache, 1000 + s, n, *encoding), metrics);
        for (auto piece = body->next(kBodyPiece); !piece.empty(); piece = body->next(kBodyPiece))
            for (const iovec& v : piece) built += v.iov_len;
    }
    const double build_us = us_since(t0, bodies);
    if (built != bytes) {
        std::fprintf(stderr, "bench_body: built %llu bytes, measured %llu\n", (unsigned long long)built,
                     (unsigned long long)bytes);
        return 1;
    }

    // One recording pass (what a frames body of up to kRecordedFrames frames costs instead of
    // both passes): the player, the prefixes, and the parts; the kernel then copies the payloads.
    uint64_t recorded = 0;
    t0 = clock_type::now();
    for (int s = 0; s < bodies; ++s)
        recorded +=
            record_frames(tex, std::make_shared<Player>(tex, cache, 1000 + s), R"({"bench":true})", n, *encoding)
                ->length;
    const double record_us = us_since(t0, bodies);
    if (recorded != bytes) {
        std::fprintf(stderr, "bench_body: recorded %llu bytes, measured %llu\n", (unsigned long long)recorded,
                     (unsigned long long)bytes);
        return 1;
    }

    // Baseline: copying one body's bytes, in kBodyPiece pieces, as the kernel's send does.
    const size_t body_bytes = size_t(bytes / uint64_t(bodies));
    std::vector<uint8_t> src(body_bytes, 0x5a), dst(kBodyPiece);
    t0 = clock_type::now();
    for (int s = 0; s < bodies; ++s)
        for (size_t off = 0; off < body_bytes; off += kBodyPiece) {
            const size_t len = std::min(kBodyPiece, body_bytes - off);
            std::memcpy(dst.data(), src.data() + off, len);
            asm volatile("" ::"r"(dst.data()) : "memory");
        }
    const double copy_us = us_since(t0, bodies);

    std::printf("\n`bench_body --texture %s --encoding %s --n %llu --bodies %d`: %zu bytes a body\n\n", texture.c_str(),
                encoding_name.c_str(), (unsigned long long)n, bodies, body_bytes);
    bench::print_table_head({"part", "µs a body", "× memcpy of the body"}, "lrr");
    bench::print_table_row(
        {"measuring pass", bench::cell("%.1f", measure_us), bench::cell("%.2f", measure_us / copy_us)});
    bench::print_table_row({"building pass", bench::cell("%.1f", build_us), bench::cell("%.2f", build_us / copy_us)});
    bench::print_table_row({"recording pass (n <= 4096: replaces both)", bench::cell("%.1f", record_us),
                            bench::cell("%.2f", record_us / copy_us)});
    bench::print_table_row({"memcpy of the body (baseline)", bench::cell("%.1f", copy_us), "1.00"});
    return 0;
}
