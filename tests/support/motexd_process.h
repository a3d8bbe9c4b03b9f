// A motexd (or any tool) run as a child process, shared by the tests (tests/server_harness.h)
// and the benchmarks (bench/load/server.cpp): fork/execve with stdout and stderr in a log file,
// the ephemeral port read back from `--port-file`, /readyz polled, SIGTERM then SIGKILL.
// No Catch2 and no exit(): a failure throws ProcessError carrying the log, which the harness
// turns into a FAIL and a benchmark into a message and exit status 1. Header-only, so either
// side includes it without a library between them.
#pragma once
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <httplib.h>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern "C" char** environ;

namespace motex::support {

namespace fs = std::filesystem;

struct ProcessError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

inline std::string read_log(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// What to run: argv[0] is a path; `env` entries ("NAME=value") are added to this environment.
struct Spawn {
    std::vector<std::string> argv;
    fs::path log;
    bool append_log = false;   // a benchmark's log gathers several runs
    std::vector<std::string> env;
};

// Starts the child. It gets SIGTERM if this thread dies first, so a crashed test or an
// interrupted benchmark leaves no server behind. Between fork and exec the child calls only
// async-signal-safe functions (the parent may have threads): argv and envp are built before.
inline pid_t spawn(const Spawn& s) {
    if (s.argv.empty()) throw ProcessError("spawn: no program");
    std::vector<char*> argv, envp;
    for (auto& a : s.argv) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    // s.env replaces the inherited entry of the same name (getenv returns the first one).
    for (auto& e : s.env) envp.push_back(const_cast<char*>(e.c_str()));
    for (char** e = environ; e && *e; ++e) {
        const char* eq = std::strchr(*e, '=');
        const size_t name = eq ? size_t(eq - *e) + 1 : std::strlen(*e);
        bool replaced = false;
        for (auto& o : s.env) replaced = replaced || o.compare(0, name, *e, name) == 0;
        if (!replaced) envp.push_back(*e);
    }
    envp.push_back(nullptr);
    const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (s.append_log ? O_APPEND : O_TRUNC);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) throw ProcessError(std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {
        ::prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (::getppid() != parent) ::_exit(127);   // the parent died before prctl
        int fd = ::open(s.log.c_str(), flags, 0644);
        if (fd >= 0) {
            ::dup2(fd, 1);
            ::dup2(fd, 2);
        }
        ::execve(argv[0], argv.data(), envp.data());
        ::_exit(127);
    }
    return pid;
}

// The exit status of a child that ended (128 + signal when a signal killed it).
inline int exit_status(int st) { return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st); }

// Runs to completion; its exit status (127: it could not be started).
inline int run_to_exit(const Spawn& s) {
    const pid_t pid = spawn(s);
    int st = 0;
    ::waitpid(pid, &st, 0);
    return exit_status(st);
}

// Polls GET /readyz until 200 or the deadline.
inline bool wait_ready(const std::string& host, int port, std::chrono::steady_clock::time_point deadline) {
    while (std::chrono::steady_clock::now() < deadline) {
        httplib::Client c(host, port);
        c.set_connection_timeout(1, 0);
        auto r = c.Get("/readyz");
        if (r && r->status == 200) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
}

// A motexd whose argv holds `--port 0 --port-file <port_file>`: started, ready, stopped.
class MotexdProcess {
public:
    MotexdProcess() = default;
    MotexdProcess(const MotexdProcess&) = delete;
    MotexdProcess& operator=(const MotexdProcess&) = delete;
    ~MotexdProcess() { stop(); }

    // Spawns it, reads the port it writes and waits for /readyz, all within `seconds`; throws
    // ProcessError (with the log) if it exits, reports no port or does not become ready.
    void start(const Spawn& s, const fs::path& port_file, double seconds, const std::string& host = "127.0.0.1") {
        log_ = s.log;
        std::error_code ec;
        fs::remove(port_file, ec);
        pid_ = spawn(s);
        const auto deadline = std::chrono::steady_clock::now() +
            std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(seconds));
        port_ = 0;
        while (std::chrono::steady_clock::now() < deadline) {
            int st = 0;
            if (::waitpid(pid_, &st, WNOHANG) == pid_) {
                pid_ = -1;
                exit_status_ = exit_status(st);
                throw ProcessError("motexd exited during startup:\n" + log());
            }
            std::ifstream f(port_file);
            int p = 0;
            if (f >> p && p > 0) {
                port_ = p;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        if (port_ <= 0) throw ProcessError("motexd did not report a port:\n" + log());
        if (!wait_ready(host, port_, deadline)) throw ProcessError("motexd did not become ready:\n" + log());
    }

    // SIGTERM; SIGKILL after `grace_seconds`. The exit status (-1: killed, or never started);
    // once it is not running, the status it ended with (of this call, or of its exit at start).
    int stop(double grace_seconds = 5) {
        if (pid_ <= 0) return exit_status_;
        ::kill(pid_, SIGTERM);
        const auto deadline = std::chrono::steady_clock::now() +
            std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(grace_seconds));
        int st = 0;
        while (::waitpid(pid_, &st, WNOHANG) != pid_) {
            if (std::chrono::steady_clock::now() > deadline) {
                ::kill(pid_, SIGKILL);
                ::waitpid(pid_, &st, 0);
                pid_ = -1;
                return exit_status_ = -1;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        pid_ = -1;
        exit_status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
        return exit_status_;
    }

    void signal(int sig) const {
        if (pid_ > 0) ::kill(pid_, sig);
    }
    pid_t pid() const { return pid_; }   // -1 when not running
    int port() const { return port_; }
    std::string log() const { return read_log(log_); }

private:
    fs::path log_;
    pid_t pid_ = -1;
    int port_ = 0;
    int exit_status_ = -1;
};

}   // namespace motex::support
