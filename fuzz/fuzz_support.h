// Helpers shared by the libFuzzer targets: entry points that read a path get the input through
// a file in a per-process temp folder (removed at exit).
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <unistd.h>

namespace motex::fuzz {

// /tmp/motex-fuzz-<pid>/, created on first use and removed when the process exits normally.
inline const std::filesystem::path& temp_dir() {
    static const std::filesystem::path dir = [] {
        auto d = std::filesystem::temp_directory_path() / ("motex-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(
                std::filesystem::temp_directory_path() / ("motex-fuzz-" + std::to_string(::getpid())), ec);
        });
        return d;
    }();
    return dir;
}

// Writes `data` to temp_dir()/name and returns the path.
inline std::string write_file(const std::string& name, std::span<const uint8_t> data) {
    const auto p = temp_dir() / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
    return p.string();
}

inline std::string write_file(const std::string& name, const std::string& text) {
    return write_file(name, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

}   // namespace motex::fuzz
