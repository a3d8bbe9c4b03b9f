// motex: build, inspect, synthesize and fetch motion textures.
#include <cstdio>
#include <exception>

#include "cli/commands.h"
#include "core/runtime/cursor.h"
#include "core/format/error.h"

int main(int argc, char** argv) {
    CLI::App app{"motex: endless, varied animation from one short mesh animation"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "motex 0.1.0");
    motex::cli::add_build(app);
    motex::cli::add_info(app);
    motex::cli::add_synth(app);
    motex::cli::add_export_base(app);
    motex::cli::add_analyze(app);
    motex::cli::add_plot(app);
    motex::cli::add_demo(app);
    motex::cli::add_fetch(app);
    motex::cli::add_play(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const motex::InputError& e) {
        std::fprintf(stderr, "motex: error: %s\n", e.what());
        return 1;
    } catch (const motex::CursorError& e) {
        std::fprintf(stderr, "motex: bad cursor: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "motex: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
