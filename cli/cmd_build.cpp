// motex build INPUT -o FILE.mtex
#include <chrono>
#include <filesystem>
#include <cstdio>

#include "cli/commands.h"
#include "cli/output_checks.h"
#include "core/tools/analysis.h"
#include "cli/progress_bar.h"
#include "core/offline/build.h"
#include "core/format/error.h"
#include "core/io/load_animation.h"
#include "core/offline/mtex_file.h"

namespace motex::cli {

void add_build(CLI::App& app) {
    struct Opts {
        std::string input, output, topology, mode = "auto";
        float fps = 30;
        bool quiet = false;
        BuildParams params;
    };
    auto o = std::make_shared<Opts>();
    auto* cmd = app.add_subcommand("build", "Build a motion texture (.mtex) from a mesh animation");
    cmd->add_option("INPUT", o->input, "folder of OBJ frames, .pc2 (with --topology), or .gltf/.glb morph animation")
        ->required();
    cmd->add_option("-o,--output", o->output, "output .mtex file")->required()->check(file_output({".mtex"}));
    cmd->add_option("--fps", o->fps, "frame rate of OBJ/PC2 input; sampling rate of glTF")
        ->capture_default_str()
        ->check(CLI::Range(0.1f, 1000.0f));
    cmd->add_option("--topology", o->topology, "base OBJ giving faces for .pc2 input");
    cmd->add_option("--threads", o->params.threads, "worker threads (0: all cores)")
        ->capture_default_str()
        ->check(CLI::Range(0, 1024));
    cmd->add_option("--transition", o->mode, "synthesized transitions: auto (measure per transition), spline, blend")
        ->capture_default_str()
        ->check(CLI::IsMember({"auto", "spline", "blend"}));
    cmd->add_option("--quantization", o->params.draco.quantization_bits, "Draco position quantization bits")
        ->capture_default_str()
        ->check(CLI::Range(8, 24));
    cmd->add_option("--grid-error", o->params.grid_error,
                    "delta frames (encoding=delta): max error per vertex as a fraction of the bounding-box "
                    "diagonal; 0 builds none")
        ->check(CLI::Range(0.0, 0.1))
        ->capture_default_str();
    cmd->add_option("--spacing", o->params.transitions.spacing, "min frames between transition locations (0: auto)")
        ->capture_default_str()
        ->check(CLI::Range(0.0f, 1e6f));
    cmd->add_option("--max-choices", o->params.transitions.max_choices, "transitions per location")
        ->capture_default_str()
        ->check(CLI::Range(1, 16));
    cmd->add_option("--max-steps", o->params.transitions.max_steps, "longest synthesized transition, in frames")
        ->capture_default_str()
        ->check(CLI::Range(2, 1000));
    cmd->add_option("--leave-probability", o->params.transitions.leave_probability,
                    "chance of taking a transition at a location (0: chosen by simulating the walk)")
        ->capture_default_str()
        ->check(CLI::Range(0.0f, 1.0f));
    cmd->add_option("--position-weight", o->params.cost.position_weight, "cost weight of position")
        ->capture_default_str();
    cmd->add_option("--velocity-weight", o->params.cost.velocity_weight, "cost weight of velocity direction")
        ->capture_default_str();
    cmd->add_option("--acceleration-weight", o->params.cost.acceleration_weight, "cost weight of acceleration")
        ->capture_default_str();
    cmd->add_option("--reversal-weight", o->params.cost.reversal_weight, "cost penalty for reversing motion")
        ->capture_default_str();
    cmd->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
    cmd->callback([o] {
        o->params.transitions.mode = o->mode == "spline" ? TransitionMode::Spline
            : o->mode == "blend"                         ? TransitionMode::Blend
                                                         : TransitionMode::Auto;
        const auto t0 = std::chrono::steady_clock::now();
        ProgressBar bar(!o->quiet);
        bar.update("load", 0, 1);
        MeshSequence seq = load_animation(o->input, LoadOptions{o->fps, o->topology, LoadLimits{}});
        MtexContents contents =
            build_texture(seq, o->params, [&](std::string_view s, double d, double t) { return bar.update(s, d, t); });
        std::vector<uint8_t> bytes = serialize_mtex(contents);
        write_file_atomic(o->output, bytes);
        bar.finish();
        const auto& st = contents.metadata["stats"];
        if (!o->quiet)
            std::fprintf(stderr, "motex: wrote %s: %u frames x %u vertices, %zu transitions, %.1f KiB, %.2f s\n",
                         o->output.c_str(), contents.frame_count, contents.vertex_count, contents.transitions.size(),
                         bytes.size() / 1024.0,
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        if (!o->quiet && !way_back_summary(contents.metadata).empty())
            std::fprintf(stderr, "motex: %s\n", way_back_summary(contents.metadata).c_str());
        (void)st;
    });
}

}   // namespace motex::cli
