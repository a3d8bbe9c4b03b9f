// motex: build, inspect, synthesize and fetch motion textures.
#include <cstdio>
#include <exception>
#include <string>

#include "cli/commands.h"
#include "core/runtime/cursor.h"
#include "core/format/error.h"

// Exit codes: 0 success, 1 the work failed (bad input file, texture, cursor, server), 2 the command
// line was rejected (unknown option, bad value, unsupported output path).
constexpr int kExitUsage = 2;

int main(int argc, char** argv) {
    CLI::App app{"motex: endless, varied animation from one short mesh animation"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("motex ") + MOTEX_VERSION);   // the CMake project version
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
        // --help and --version exit 0; every other rejected command line exits 2 (the shell's
        // convention for usage errors), not CLI11's own codes (105, 106...).
        return app.exit(e) == 0 ? 0 : kExitUsage;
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
