// motex plot FILE.mtex -o cost.png
#include <fstream>

#include "cli/commands.h"
#include "cli/output_checks.h"
#include "core/runtime/motion_texture.h"
#include "core/offline/mtex_file.h"
#include "core/tools/plot.h"

namespace motex::cli {

void add_plot(CLI::App& app) {
    auto file = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto scale = std::make_shared<int>(0);
    auto* cmd = app.add_subcommand("plot", "Cost-matrix heatmap with the chosen transitions marked (PNG)");
    cmd->add_option("FILE", *file, ".mtex file")->required();
    cmd->add_option("-o,--output", *out, "output .png")->required()->check(file_output({".png"}));
    cmd->add_option("--scale", *scale, "pixels per frame (0: fit about 512 px)")->check(CLI::Range(0, 64));
    cmd->callback([file, out, scale] {
        auto t = MotionTexture::open(*file);
        PlotOptions opt;
        opt.scale = *scale;
        std::vector<uint8_t> png = plot_cost_matrix_png(t->cost_matrix(), t->frame_count(), t->transitions(), opt);
        write_file_atomic(*out, png);
    });
}

}   // namespace motex::cli
