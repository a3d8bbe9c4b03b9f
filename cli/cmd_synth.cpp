// motex synth FILE.mtex --frames N --seed S -o OUT (.pc2, .glb, or a folder of OBJ frames)
#include <cstdio>
#include <cstring>

#include "cli/commands.h"
#include "core/io/load_animation.h"
#include "core/runtime/player.h"

namespace motex::cli {

void add_synth(CLI::App& app) {
    struct Opts {
        std::string file, output, seed = "0", cursor;
        uint64_t frames = 0;
        bool print_cursor = false;
    };
    auto o = std::make_shared<Opts>();
    auto* cmd = app.add_subcommand("synth", "Synthesize N frames of new animation");
    cmd->add_option("FILE", o->file, ".mtex file")->required();
    cmd->add_option("-n,--frames", o->frames, "frames to synthesize")->required()->check(CLI::Range(1, 10000000));
    cmd->add_option("--seed", o->seed, "random seed (same seed, same frames)")->capture_default_str();
    cmd->add_option("--cursor", o->cursor, "resume from a cursor instead of starting fresh");
    cmd->add_option("-o,--output", o->output, "x.pc2, x.glb, or a folder for OBJ frames")->required();
    cmd->add_flag("--print-cursor", o->print_cursor, "print the cursor that continues after the last frame");
    cmd->callback([o] {
        auto tex = MotionTexture::open(o->file);
        auto cache = std::make_shared<MorphCache>();
        std::unique_ptr<Player> player =
            o->cursor.empty() ? std::make_unique<Player>(tex, cache, parse_seed(o->seed, "--seed"))
                              : std::make_unique<Player>(tex, cache, decode_cursor(o->cursor));
        MeshSequence out;
        out.name = tex->name();
        out.fps = tex->fps();
        out.vertex_count = tex->vertex_count();
        out.frame_count = uint32_t(o->frames);
        out.triangles.assign(tex->triangles().begin(), tex->triangles().end());
        out.positions.resize(size_t(o->frames) * out.floats_per_frame());
        for (uint64_t i = 0; i < o->frames; ++i)
            std::memcpy(out.frame(uint32_t(i)), player->next().positions, out.floats_per_frame() * sizeof(float));
        save_animation(out, o->output);
        if (o->print_cursor) std::printf("%s\n", encode_cursor(player->cursor()).c_str());
    });
}

}  // namespace motex::cli
