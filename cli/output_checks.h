// Checks of output paths, attached to the -o options so a wrong path fails at parse time (exit
// 2, main.cpp) before minutes of work, never after, and never as a silently different format.
#pragma once
#include <CLI/CLI.hpp>
#include <initializer_list>
#include <string>

namespace motex::cli {

// An animation: x.pc2, x.glb or a folder of OBJ frames (core/io/output_kind.h); a file's
// folder must exist.
CLI::Validator animation_output();

// A file with one of `extensions` (lower-case, with the dot: ".mtex") in an existing folder.
CLI::Validator file_output(std::initializer_list<const char*> extensions);

}   // namespace motex::cli
