// Writing a whole file so that readers see the old file or the new one, never a part: a temp file
// in the same directory, fsync, rename over the target, fsync the directory. Every output of
// motex (textures, exports, plots) and every upload of motexd goes through it.
#pragma once
#include <cstdint>
#include <span>
#include <string>

namespace motex {

// Throws std::runtime_error naming the file and the system error; leaves no temp file behind.
void write_file_atomic(const std::string& path, std::span<const uint8_t> bytes);

}   // namespace motex
