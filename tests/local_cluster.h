// docker/local-cluster.sh as a test fixture: three real motexd over one library directory
// and Debian's nginx in front, on four free consecutive loopback ports, with its state in a
// temp dir; stopped by the destructor, or by a watchdog if the test process dies first.
// Header-only (tests/CMakeLists.txt builds one binary per tests/test_*.cpp).
#pragma once
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>

#include "tests/server_harness.h"

namespace motex::test {

inline bool port_free(int port) {
    int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(uint16_t(port));
    const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    ::close(fd);
    return ok;
}

// Four consecutive free loopback ports: nginx on P, the replicas on P+1..P+3.
inline int free_port_block() {
    std::mt19937 rng(std::random_device{}());
    for (int attempt = 0; attempt < 200; ++attempt) {
        const int p = 20000 + int(rng() % 30000);
        if (port_free(p) && port_free(p + 1) && port_free(p + 2) && port_free(p + 3)) return p;
    }
    FAIL("no four free consecutive ports");
    return 0;
}

// docker/local-cluster.sh with its state in a temp dir; stopped by the destructor.
class Cluster {
public:
    explicit Cluster(const std::string& name, const std::string& env = {}) : tmp_(name) {
        lib_ = tmp_ / "library";
        fs::create_directories(lib_);
        // The first replica runs with --demo: the demo ids exist, so nothing is built.
        write_bytes(lib_ / "flag.mtex", demo_mtex("flag", 60));
        write_bytes(lib_ / "tree.mtex", demo_mtex("flag", 60, 3));
        port_ = free_port_block();
        script_ = (::motex::test::source_dir() / "docker" / "local-cluster.sh").string();
        env_ = "MOTEX_CLUSTER_DIR=" + (tmp_ / "state").string() + " " + env;
        auto r = run(env_ + " bash " + script_ + " start --port " + std::to_string(port_) + " --library " +
                     lib_.string() + " --motexd " + binary("motexd").string());
        started_ = true;
        // If this process dies without its destructors (an abort, a ctest timeout), a watchdog
        // stops the cluster: its processes are the script's children, not ours.
        run("(" + env_ + " nohup bash -c 'while kill -0 " + std::to_string(::getpid()) +
            " 2>/dev/null; do sleep 1; done; bash " + script_ + " stop' >/dev/null 2>&1 &)");
        INFO(r.output << logs());
        REQUIRE(r.status == 0);
        token_ = read_text(tmp_ / "state" / "token");
        REQUIRE_FALSE(token_.empty());
    }
    ~Cluster() {
        if (started_) run(env_ + " bash " + script_ + " stop");
    }
    Cluster(const Cluster&) = delete;
    Cluster& operator=(const Cluster&) = delete;

    httplib::Client nginx() const { return client(port_); }
    httplib::Client replica(int i) const { return client(port_ + 1 + i); }
    httplib::Headers bearer() const { return {{"Authorization", "Bearer " + token_}}; }
    const fs::path& library() const { return lib_; }
    pid_t replica_pid(int i) const {
        return pid_t(std::stol(read_text(tmp_ / "state" / ("motexd" + std::to_string(i + 1) + ".pid"))));
    }
    std::string logs() const {
        std::string out;
        for (int i = 1; i <= 3; ++i) {
            std::string l = read_text(tmp_ / "state" / ("motexd" + std::to_string(i) + ".log"));
            out += "--- motexd" + std::to_string(i) + " (last 3000 bytes)\n" +
                l.substr(l.size() > 3000 ? l.size() - 3000 : 0);
        }
        return out;
    }
    double metric(int i, const std::string& name) const {
        auto c = replica(i);
        auto r = c.Get("/metrics");
        if (!r) return -1;
        auto p = r->body.find("\n" + name + " ");
        return p == std::string::npos ? -1 : std::stod(r->body.substr(p + name.size() + 2));
    }

private:
    static httplib::Client client(int port) {
        httplib::Client c("127.0.0.1", port);
        c.set_connection_timeout(5);
        c.set_read_timeout(30);
        return c;
    }
    TempDir tmp_;
    fs::path lib_;
    int port_ = 0;
    std::string script_, env_, token_;
    bool started_ = false;
};

// Seconds until `done(replica)` holds on every replica (polled every 5 ms), the slowest one's;
// -1 if one did not get there within kBound + 10 s.

}   // namespace motex::test
