// Subcommands of the `motex` CLI; each cmd_*.cpp adds one to the app.
#pragma once
#include <CLI/CLI.hpp>

namespace motex::cli {

void add_build(CLI::App& app);
void add_info(CLI::App& app);
void add_synth(CLI::App& app);
void add_export_base(CLI::App& app);   // cmd_export_base.cpp: the base mesh of a PC2
void add_analyze(CLI::App& app);
void add_plot(CLI::App& app);
void add_demo(CLI::App& app);
void add_fetch(CLI::App& app);   // cmd_fetch.cpp: client of motexd
void add_play(CLI::App& app);    // cmd_play.cpp: client of motexd

// Parses a u64 seed given in decimal; throws CLI::ValidationError naming the option.
uint64_t parse_seed(const std::string& text, const std::string& option);

}   // namespace motex::cli
