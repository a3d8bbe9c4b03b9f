// Starting and stopping the benchmarks' own motexd (and running `motex build`): posix_spawn with
// the output in a log file, the ephemeral port read back from --port-file, SIGTERM then SIGKILL.
// The bench counterpart of tests/server_harness.h's Motexd, without Catch2 (failures exit with
// a message instead of a REQUIRE). Header-only: bench/CMakeLists.txt builds one binary per file.
#pragma once
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern "C" char** environ;

namespace motex::bench {

namespace fs = std::filesystem;

[[noreturn]] inline void die(const std::string& tool, const std::string& msg) {
    std::fprintf(stderr, "%s: %s\n", tool.c_str(), msg.c_str());
    std::exit(1);
}

// The folder of the running binary (bench/ in the build tree).
inline fs::path self_dir() {
    std::error_code ec;
    auto p = fs::read_symlink("/proc/self/exe", ec);
    return ec ? fs::current_path() : p.parent_path();
}

// The motexd child, killed by the signal handler so an interrupted benchmark leaves no server.
inline pid_t g_child = 0;
inline void kill_child_and_exit(int sig) {
    if (g_child > 0) kill(g_child, SIGKILL);
    _exit(128 + sig);
}
inline void kill_child_on_signals() {
    signal(SIGINT, kill_child_and_exit);
    signal(SIGTERM, kill_child_and_exit);
}

// Starts args[0] with stdout and stderr appended to `log`.
inline pid_t spawn(const std::string& tool, const std::vector<std::string>& args, const std::string& log) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = 0;
    int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) die(tool, "cannot start " + args[0] + ": " + std::strerror(rc));
    return pid;
}

// Runs to completion; the exit status (128 when killed by a signal).
inline int run_wait(const std::string& tool, const std::vector<std::string>& args, const std::string& log) {
    pid_t pid = spawn(tool, args, log);
    int st = 0;
    waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

// A motexd started with `--port 0 --port-file <port_file>` among its args.
struct MotexdProcess {
    pid_t pid = 0;
    int port = 0;

    // Starts it and waits (up to `seconds`) for the port it writes; exits with the log if it dies.
    void start(const std::string& tool, const std::vector<std::string>& args, const fs::path& port_file,
               const std::string& log, double seconds = 60) {
        pid = spawn(tool, args, log);
        g_child = pid;
        const int polls = int(seconds * 20);
        for (int i = 0; i < polls; ++i) {   // a demo build can take a few seconds
            int st;
            if (waitpid(pid, &st, WNOHANG) == pid) {
                pid = 0;
                g_child = 0;
                std::ifstream f(log);
                std::stringstream ss;
                ss << f.rdbuf();
                die(tool, "motexd exited at start:\n" + ss.str());
            }
            std::ifstream pf(port_file);
            int p = 0;
            if (pf >> p && p > 0) {
                port = p;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        if (!port) die(tool, "motexd did not report a port in " + std::to_string(int(seconds)) + " s");
    }

    // SIGTERM, then SIGKILL after 10 s.
    void stop() {
        if (pid <= 0) return;
        kill(pid, SIGTERM);
        for (int i = 0; i < 200; ++i) {
            int st;
            if (waitpid(pid, &st, WNOHANG) == pid) {
                pid = 0;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        if (pid > 0) {
            kill(pid, SIGKILL);
            waitpid(pid, nullptr, 0);
        }
        pid = 0;
        g_child = 0;
    }
    ~MotexdProcess() { stop(); }
};

}   // namespace motex::bench
