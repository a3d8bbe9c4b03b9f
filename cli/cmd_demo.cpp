// motex demo flag|tree -o DIR [--frames N]
#include <cstdio>

#include "cli/commands.h"
#include "cli/output_checks.h"
#include "core/tools/demo.h"
#include "core/io/load_animation.h"

namespace motex::cli {

void add_demo(CLI::App& app) {
    auto name = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto frames = std::make_shared<int>(0);
    std::vector<std::string> names;
    for (const char* const* n = demo_names(); *n; ++n) names.push_back(*n);
    auto* cmd = app.add_subcommand("demo", "Write a procedural demo animation (OBJ frames, or .pc2/.glb by extension)");
    cmd->add_option("NAME", *name, "demo to generate")->required()->check(CLI::IsMember(names));
    cmd->add_option("-o,--output", *out, "folder for OBJ frames (DIR/ or no extension), or x.pc2 / x.glb")
        ->required()
        ->check(animation_output());
    cmd->add_option("--frames", *frames, "frames (0: the demo's default)")->check(CLI::Range(0, 100000));
    cmd->callback([name, out, frames] {
        MeshSequence seq = make_demo(*name, *frames);
        save_animation(seq, *out);
        std::fprintf(stderr, "motex: wrote %s demo: %u frames x %u vertices to %s\n", name->c_str(), seq.frame_count,
                     seq.vertex_count, out->c_str());
    });
}

}   // namespace motex::cli
