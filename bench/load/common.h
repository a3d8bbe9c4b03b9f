// What every part of bench_load shares: the clock, the exit on a fatal error, where it runs from.
#pragma once
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>

namespace motex::bench {

using Clock = std::chrono::steady_clock;

inline int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

// Prints "bench_load: msg" and exits with status 1.
[[noreturn]] void die(const std::string& msg);

// The folder of the running binary (bench/ in the build tree).
std::filesystem::path self_dir();

}   // namespace motex::bench
