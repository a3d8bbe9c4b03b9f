// Plays a texture with the runtime library alone (motex_runtime, not the builder): the
// offline/runtime split is a link-time fact, not a convention. ctest builds a demo texture with
// the CLI, then runs this on it.
//   runtime_link_check FILE.mtex FRAMES
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "core/runtime/morph_cache.h"
#include "core/runtime/motion_texture.h"
#include "core/runtime/player.h"

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: runtime_link_check FILE.mtex FRAMES\n");
        return 2;
    }
    try {
        auto texture = motex::MotionTexture::open(argv[1]);
        auto cache = std::make_shared<motex::MorphCache>();
        motex::Player player(texture, cache, 7);
        const long n = std::atol(argv[2]);
        long synthesized = 0;
        for (long i = 0; i < n; ++i) {
            const motex::PlayedFrame& f = player.next();
            if (f.positions == nullptr || f.encoded.empty()) {
                std::fprintf(stderr, "frame %ld has no positions or encoding\n", i);
                return 1;
            }
            synthesized += f.source_frame == motex::kNoFrame;
        }
        std::printf("played %ld frames (%ld synthesized) with motex_runtime only\n", n, synthesized);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "runtime_link_check: %s\n", e.what());
        return 1;
    }
}
