// A progress bar on stderr for long work: redrawn at most 10 times a second, only when stderr
// is a terminal. Off a terminal, `build` logs one line per stage (kStageLines); synth, analyze
// and fetch print nothing (kTerminalOnly), so their stderr stays what scripts parse.
#pragma once
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <string_view>
#include <unistd.h>

namespace motex::cli {

class ProgressBar {
public:
    enum Mode { kStageLines, kTerminalOnly };
    explicit ProgressBar(bool enabled, Mode mode = kStageLines)
        : enabled_(enabled && (mode == kStageLines || ::isatty(2))), tty_(::isatty(2)) {}
    ~ProgressBar() { finish(); }

    bool update(std::string_view stage, double done, double total) {
        if (!enabled_) return true;
        std::lock_guard lock(mutex_);
        auto now = std::chrono::steady_clock::now();
        bool new_stage = stage != stage_;
        if (new_stage) {
            end_line();
            stage_ = std::string(stage);
            stage_start_ = now;
            if (!tty_) std::fprintf(stderr, "motex: %s...\n", stage_.c_str());
        }
        if (tty_ && (new_stage || now - last_ > std::chrono::milliseconds(100) || done >= total)) {
            last_ = now;
            double f = total > 0 ? std::min(1.0, done / total) : 0;
            int filled = int(f * 30);
            double elapsed = std::chrono::duration<double>(now - stage_start_).count();
            double eta = f > 0.01 ? elapsed * (1 - f) / f : 0;
            std::fprintf(stderr, "\r%-12s [%.*s%*s] %5.1f%%  %5.1fs  eta %4.0fs", stage_.c_str(), filled,
                         "##############################", 30 - filled, "", 100 * f, elapsed, eta);
            std::fflush(stderr);
            drawn_ = true;
        }
        return true;
    }
    void finish() {
        std::lock_guard lock(mutex_);
        end_line();
    }

private:
    void end_line() {
        if (drawn_) std::fputc('\n', stderr);
        drawn_ = false;
    }
    bool enabled_, tty_, drawn_ = false;
    std::mutex mutex_;
    std::string stage_;
    std::chrono::steady_clock::time_point stage_start_, last_;
};

}   // namespace motex::cli
