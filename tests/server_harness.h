// Test harness for motexd: starts the real binary on an ephemeral port over a library
// directory, waits for /readyz, and stops it with SIGTERM (SIGKILL after 5 s); the process
// control is tests/support/motexd_process.h. Header-only so tests/CMakeLists.txt needs no
// change. Plus helpers: demo textures (built once per test binary) and a stream reader over
// httplib::Client with proto/stream.h's decoder.
#pragma once
#include <algorithm>
#include <catch2/catch.hpp>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <httplib.h>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "core/offline/build.h"
#include "core/runtime/cursor.h"
#include "core/tools/demo.h"
#include "core/offline/mtex_file.h"
#include "proto/stream.h"
#include "tests/support/motexd_process.h"
#include "tests/test_support.h"

namespace motex::test {

namespace fs = std::filesystem;

// .mtex bytes of a small demo texture, built once per build tree (test::cached_mtex) and kept
// per process.
inline const std::vector<uint8_t>& demo_mtex(const std::string& name = "flag", int frames = 60, int variant = 0) {
    static std::mutex mutex;
    static std::map<std::string, std::vector<uint8_t>> cache;
    std::lock_guard lock(mutex);
    std::string key = name + "/" + std::to_string(frames) + "/" + std::to_string(variant);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    BuildParams params;
    // A variant changes the build (and so the version) without changing the animation.
    if (variant) params.transitions.max_choices = 1 + variant;
    return cache.emplace(key, demo_mtex_bytes(name, frames, params)).first->second;
}

inline void write_bytes(const fs::path& p, const std::vector<uint8_t>& b) {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

// The setup of a server test: a library folder DIR/lib holding the 60-frame demo flag
// (flag.mtex) and a token file DIR/token; auth() are the flags that make motexd require it.
struct ServerLibrary {
    TempDir dir;
    fs::path lib = dir / "lib";
    fs::path token_file = dir / "token";
    explicit ServerLibrary(const std::string& name, const std::string& token = "test-token") : dir{name} {
        fs::create_directories(lib);
        write_bytes(lib / "flag.mtex", demo_mtex("flag", 60));
        std::ofstream(token_file) << token << "\n";
    }
    std::vector<std::string> auth(std::vector<std::string> more = {}) const {
        more.insert(more.begin(), {"--token-file", token_file.string()});
        return more;
    }
};

// The real motexd over `library`, on an ephemeral loopback port, ready when constructed
// (process control: tests/support/motexd_process.h, shared with bench_load).
class Motexd {
public:
    // `args` are extra flags (e.g. {"--token-file", path}); `env` entries "NAME=value".
    explicit Motexd(const fs::path& library, std::vector<std::string> args = {}, std::vector<std::string> env = {}) {
        ::signal(SIGPIPE, SIG_IGN);   // a server closing early (413) must not kill the test
        static int counter = 0;
        const std::string stem = "motexd-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
        const fs::path port_file = library.parent_path() / (stem + ".port");
        support::Spawn spawn{{binary("motexd").string(), "--library", library.string(), "--port", "0", "--port-file",
                              port_file.string()},
                             library.parent_path() / (stem + ".log"),
                             false,
                             std::move(env)};
        auto& argv_s = spawn.argv;
        // 400 threads unless the test sets its own.
        if (std::find(args.begin(), args.end(), "--threads") == args.end()) {
            argv_s.push_back("--threads");
            argv_s.push_back("400");
        }
        for (auto& a : args) argv_s.push_back(a);
        // Every motexd of a test shares the built-in cursor key (what this process encodes with),
        // as replicas share a key file, unless the test passes its own.
        if (std::find(args.begin(), args.end(), "--cursor-key-file") == args.end()) {
            const fs::path key = library.parent_path() / ("cursor-key-" + std::to_string(::getpid()));
            std::ofstream(key, std::ios::binary | std::ios::trunc) << default_cursor_key();
            argv_s.push_back("--cursor-key-file");
            argv_s.push_back(key.string());
        }
        try {
            process_.start(spawn, port_file, 30);
        } catch (const support::ProcessError& e) {
            FAIL(e.what());
        }
    }
    Motexd(const Motexd&) = delete;
    Motexd& operator=(const Motexd&) = delete;

    int port() const { return process_.port(); }
    pid_t pid() const { return process_.pid(); }
    httplib::Client client() const {
        httplib::Client c("127.0.0.1", port());
        c.set_connection_timeout(5);
        c.set_read_timeout(20);
        return c;
    }
    std::string log() const { return process_.log(); }

    // Sends SIGTERM; waits (SIGKILL after 5 s). Returns the exit status (-1: killed / not running).
    int stop() { return process_.stop(5); }
    void signal(int sig) const { process_.signal(sig); }

    // A metric value from /metrics (first sample whose name+labels start with `name`).
    double metric(const std::string& name) const {
        auto c = client();
        auto r = c.Get("/metrics");
        if (!r || r->status != 200) return -1;
        std::istringstream in(r->body);
        std::string line;
        while (std::getline(in, line)) {
            if (line.empty() || line[0] == '#') continue;
            auto sp = line.rfind(' ');
            if (line.substr(0, sp) == name) return std::stod(line.substr(sp + 1));
        }
        return -1;
    }

    // Counters and gauges move after the bytes leave (sent bytes, frames, active streams), so a
    // client that has read a whole body can scrape before the sending thread counts it: poll until
    // `done(value)` holds (at most 5 s), then return the value.
    double metric_when(const std::string& name, const std::function<bool(double)>& done) const {
        double v = metric(name);
        for (int i = 0; i < 200 && !done(v); ++i) {
            std::this_thread::sleep_for(std::chrono::milliseconds(25));
            v = metric(name);
        }
        return v;
    }
    double metric_reaching(const std::string& name, double at_least) const {
        return metric_when(name, [at_least](double v) { return v >= at_least; });
    }

private:
    support::MotexdProcess process_;
};

// A decoded stream response.
struct StreamResult {
    int status = 0;
    httplib::Headers headers;
    std::string raw;   // every byte received
    std::vector<proto::Message> messages;
    std::string error;   // decoder / transport error
    std::vector<const proto::Message*> of(proto::MsgType t) const {
        std::vector<const proto::Message*> out;
        for (auto& m : messages)
            if (m.is(t)) out.push_back(&m);
        return out;
    }
    std::vector<const proto::Message*> frames() const { return of(proto::MsgType::Frame); }
    nlohmann::json hello() const {
        auto h = of(proto::MsgType::Hello);
        return h.empty() ? nlohmann::json() : nlohmann::json::parse(h[0]->text());
    }
    nlohmann::json end() const {
        auto h = of(proto::MsgType::End);
        return h.empty() ? nlohmann::json() : nlohmann::json::parse(h.back()->text());
    }
};

// GETs a stream; `stop(messages)` returning true disconnects (after that message).
inline StreamResult read_stream(httplib::Client& c, const std::string& path,
                                std::function<bool(const StreamResult&)> stop = {}) {
    StreamResult r;
    proto::StreamDecoder dec;
    bool failed = false;
    auto res = c.Get(
        path,
        [&](const httplib::Response& resp) {
            r.status = resp.status;
            r.headers = resp.headers;
            return true;
        },
        [&](const char* data, size_t n) {
            if (r.status != 200) {
                r.raw.append(data, n);
                return true;
            }
            r.raw.append(data, n);
            dec.feed(data, n);
            try {
                while (auto m = dec.next()) {
                    r.messages.push_back(std::move(*m));
                    if (stop && stop(r)) return false;
                }
            } catch (const std::exception& e) {
                r.error = e.what();
                failed = true;
                return false;
            }
            return true;
        });
    if (!res && r.status == 0) r.error = "transport: " + httplib::to_string(res.error());
    (void)failed;
    return r;
}

// Frames as (index, bytes-of-payload) for comparisons.
inline std::vector<std::pair<uint64_t, std::vector<uint8_t>>> frame_list(const StreamResult& r) {
    std::vector<std::pair<uint64_t, std::vector<uint8_t>>> out;
    for (auto* m : r.frames()) out.emplace_back(m->frame_header().index, m->payload);
    return out;
}

inline nlohmann::json json_of(const httplib::Result& r) {
    REQUIRE(r);
    return nlohmann::json::parse(r->body);
}

inline void check_error(const httplib::Result& r, int status, const std::string& parameter = {}) {
    REQUIRE(r);
    INFO(r->body);
    CHECK(r->status == status);
    auto j = nlohmann::json::parse(r->body, nullptr, false);
    REQUIRE(j.is_object());
    REQUIRE(j.contains("error"));
    CHECK(j["error"]["code"].is_string());
    CHECK(j["error"]["message"].is_string());
    if (!parameter.empty()) CHECK(j["error"].value("parameter", "") == parameter);
}

}   // namespace motex::test
