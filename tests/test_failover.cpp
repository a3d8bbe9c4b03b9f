// Failover through nginx: three real motexd over one library, Debian's nginx in front with the
// settings of docker/nginx.conf. A client streams through nginx; after ~60 frames the replica
// serving it is killed with SIGKILL; the client reconnects through nginx with its last cursor,
// drops frames it already has and goes on to 200 frames. The result must equal an uncut
// reference (frames?n=200 with the same seed, from another replica): indices 0..199 with no
// gap or repeat, every frame's header and Draco bytes identical.
//
// Skipped (test::skip_missing, exit 77) when /usr/sbin/nginx is absent.
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/offline/build.h"
#include "core/tools/demo.h"
#include "core/offline/mtex_file.h"
#include "proto/stream.h"
#include "tests/server_harness.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using namespace motex;
using namespace motex::test;
using Clock = std::chrono::steady_clock;

namespace {

const char* kNginx = "/usr/sbin/nginx";

int free_port() {
    int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    int port = ntohs(a.sin_port);
    ::close(fd);
    return port;
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
    for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
        s.replace(p, from.size(), to);
}

// docker/nginx.conf with the replicas, the listen address and the paths made local.
std::string nginx_conf(const fs::path& prefix, int listen_port, const std::vector<int>& replicas) {
    fs::path src = ::motex::test::source_dir() / "docker" / "nginx.conf";
    std::string conf = read_text(src);
    REQUIRE_FALSE(conf.empty());
    for (size_t i = 0; i < replicas.size(); ++i)
        replace_all(conf, "server motexd" + std::to_string(i + 1) + ":8080",
                    "server 127.0.0.1:" + std::to_string(replicas[i]));
    REQUIRE(conf.find("listen 80;") != std::string::npos);
    replace_all(conf, "listen 80;", "listen 127.0.0.1:" + std::to_string(listen_port) + ";");
    replace_all(conf, "/tmp/nginx-run", prefix.string());
    replace_all(conf, "error_log /dev/stderr", "error_log " + (prefix / "error.log").string());
    replace_all(conf, "access_log /dev/stdout", "access_log " + (prefix / "access.log").string());
    replace_all(conf, "worker_processes auto;", "worker_processes 1;");
    if (::geteuid() == 0) conf = "user root;\n" + conf;   // workers write into the test's temp dir
    return conf;
}

class Nginx {
public:
    Nginx(const fs::path& prefix, int port, const std::vector<int>& replicas) : prefix_(prefix), port_(port) {
        fs::create_directories(prefix);
        fs::path conf = prefix / "nginx.conf";
        {
            std::ofstream f(conf);
            f << nginx_conf(prefix, port, replicas);
        }
        fs::path log = prefix / "stderr.log";
        pid_ = ::fork();
        REQUIRE(pid_ >= 0);
        if (pid_ == 0) {
            int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            if (fd >= 0) {
                ::dup2(fd, 1);
                ::dup2(fd, 2);
            }
            ::execl(kNginx, kNginx, "-p", prefix.c_str(), "-c", conf.c_str(), "-g", "daemon off;", (char*)nullptr);
            ::_exit(127);
        }
        auto deadline = Clock::now() + std::chrono::seconds(10);
        while (Clock::now() < deadline) {
            int st;
            if (::waitpid(pid_, &st, WNOHANG) == pid_) {
                pid_ = -1;
                FAIL("nginx exited at start:\n" << read_text(log) << read_text(prefix / "error.log"));
            }
            httplib::Client c("127.0.0.1", port_);
            c.set_connection_timeout(1);
            auto r = c.Get("/nginx-health");
            if (r && r->status == 200) return;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        FAIL("nginx did not come up:\n" << read_text(log) << read_text(prefix / "error.log"));
    }
    ~Nginx() {
        if (pid_ <= 0) return;
        ::kill(pid_, SIGTERM);   // fast shutdown of master and workers
        auto deadline = Clock::now() + std::chrono::seconds(5);
        int st;
        while (::waitpid(pid_, &st, WNOHANG) != pid_) {
            if (Clock::now() > deadline) {
                ::kill(pid_, SIGKILL);
                ::waitpid(pid_, &st, 0);
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    }
    Nginx(const Nginx&) = delete;
    Nginx& operator=(const Nginx&) = delete;
    int port() const { return port_; }
    std::string logs() const { return read_text(prefix_ / "error.log") + read_text(prefix_ / "access.log"); }

private:
    fs::path prefix_;
    int port_;
    pid_t pid_ = -1;
};

struct Received {
    std::map<uint64_t, std::vector<uint8_t>> frames;   // index -> FRAME payload (header + Draco)
    std::optional<uint64_t> last_index;
    std::string cursor;
    uint64_t cursor_next = 0;
    uint64_t duplicates = 0, gaps = 0;
    int connections = 0;
};

}   // namespace

TEST_CASE("a stream through nginx survives kill -9 of its replica, frame-exact", "[failover][server]") {
    if (!fs::exists(kNginx)) test::skip_missing(kNginx);
    const auto t_start = Clock::now();
    TempDir tmp("failover");
    fs::path lib = tmp / "library";
    fs::create_directories(lib);
    {
        MeshSequence seq = make_demo("flag", 60);
        auto bytes = serialize_mtex(build_texture(seq, BuildParams{}));
        write_file_atomic((lib / "flag.mtex").string(), bytes);
    }

    std::vector<std::unique_ptr<Motexd>> replicas;
    for (int i = 0; i < 3; ++i) replicas.push_back(std::make_unique<Motexd>(lib));
    std::vector<int> ports;
    for (auto& r : replicas) ports.push_back(r->port());
    Nginx nginx(tmp / "nginx", free_port(), ports);

    const std::string path = "/v1/textures/flag/stream?seed=7&fps=60";
    const uint64_t kTotal = 200, kKillAfter = 60;
    Received got;
    int killed = -1;
    std::string kill_note;

    auto serving_replica = [&]() -> int {
        // The one motexd with a stream open (nothing else streams in this test).
        for (int attempt = 0; attempt < 50; ++attempt) {
            int found = -1, count = 0;
            for (int i = 0; i < 3; ++i) {
                if (i == killed) continue;
                if (replicas[size_t(i)]->metric("motexd_streams_active") >= 1) {
                    found = i;
                    ++count;
                }
            }
            if (count == 1) return found;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        return -1;
    };

    auto deadline = Clock::now() + std::chrono::seconds(40);
    std::vector<std::string> outcomes;
    while (got.frames.size() < kTotal && Clock::now() < deadline) {
        std::string target = path;
        if (!got.cursor.empty()) target += "&cursor=" + got.cursor;
        httplib::Client c("127.0.0.1", nginx.port());
        c.set_connection_timeout(2);
        c.set_read_timeout(5);
        proto::StreamDecoder dec;
        int status = 0;
        std::string body, decode_error;
        bool ended = false;
        ++got.connections;
        auto res = c.Get(
            target,
            [&](const httplib::Response& r) {
                status = r.status;
                return true;
            },
            [&](const char* data, size_t n) {
                if (status != 200) {
                    body.append(data, n);
                    return true;
                }
                dec.feed(data, n);
                try {
                    while (auto m = dec.next()) {
                        if (m->is(proto::MsgType::Frame)) {
                            uint64_t idx = m->frame_header().index;
                            if (got.last_index && idx <= *got.last_index) {
                                ++got.duplicates;
                                continue;
                            }
                            if (got.last_index && idx != *got.last_index + 1) ++got.gaps;
                            got.last_index = idx;
                            got.frames.emplace(idx, std::move(m->payload));
                            if (got.frames.size() == kKillAfter && killed < 0) {
                                int r = serving_replica();
                                if (r >= 0) {
                                    replicas[size_t(r)]->signal(SIGKILL);
                                    killed = r;
                                } else {
                                    kill_note = "could not tell which replica serves the stream";
                                }
                            }
                            if (got.frames.size() >= kTotal) return false;
                        } else if (m->is(proto::MsgType::Cursor)) {
                            got.cursor.assign(m->cursor_text());
                            got.cursor_next = m->cursor_next_index();
                        } else if (m->is(proto::MsgType::End) || m->is(proto::MsgType::Error)) {
                            ended = true;
                            body.assign(m->text());
                            return false;
                        }
                    }
                } catch (const std::exception& e) {
                    decode_error = e.what();
                    return false;
                }
                return true;
            });
        outcomes.push_back("connection " + std::to_string(got.connections) + ": status " + std::to_string(status) +
                           ", " + (res ? "ok" : httplib::to_string(res.error())) + ", frames so far " +
                           std::to_string(got.frames.size()) + (ended ? ", ended: " + body : "") +
                           (decode_error.empty() ? "" : ", decode error: " + decode_error));
        INFO(outcomes.back());
        REQUIRE(decode_error.empty());
        REQUIRE_FALSE(ended);
        if (status != 0 && status != 200) {
            // 502/503 while nginx notices the dead replica: retry shortly.
            REQUIRE((status == 502 || status == 503 || status == 504));
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
    }
    std::string history;
    for (auto& o : outcomes) history += o + "\n";
    INFO(history << "nginx logs:\n" << nginx.logs());
    REQUIRE(kill_note.empty());
    REQUIRE(killed >= 0);
    REQUIRE(got.frames.size() == kTotal);
    CHECK(got.connections >= 2);   // the kill cut the first connection
    CHECK(got.gaps == 0);

    // The killed replica is gone; the others still serve.
    int st = 0;
    CHECK(::waitpid(replicas[size_t(killed)]->pid(), &st, WNOHANG) != 0);

    // Uncut reference from a surviving replica.
    int ref = (killed + 1) % 3;
    auto c = replicas[size_t(ref)]->client();
    auto r = c.Get("/v1/textures/flag/frames?n=200&seed=7");
    REQUIRE(r);
    REQUIRE(r->status == 200);
    auto msgs = proto::decode_all(r->body);
    std::vector<const proto::Message*> ref_frames;
    for (auto& m : msgs)
        if (m.is(proto::MsgType::Frame)) ref_frames.push_back(&m);
    REQUIRE(ref_frames.size() == kTotal);

    uint64_t expect = 0;
    size_t k = 0;
    int mismatched = 0;
    for (auto& [idx, payload] : got.frames) {
        REQUIRE(idx == expect);   // 0..199: contiguous, no repeats (map keys are unique)
        const auto& rf = *ref_frames[k];
        CHECK(rf.frame_header().index == idx);
        proto::FrameHeader mine = proto::FrameHeader::read(payload.data());
        if (!(mine == rf.frame_header()) || payload != rf.payload) {
            ++mismatched;
            UNSCOPED_INFO("frame " << idx << " differs from the reference");
        }
        ++expect;
        ++k;
    }
    CHECK(mismatched == 0);
    CHECK(got.frames.begin()->first == 0);
    CHECK(got.frames.rbegin()->first == kTotal - 1);

    double secs = std::chrono::duration<double>(Clock::now() - t_start).count();
    CHECK(secs < 60);
    // Reap the killed replica (its destructor would SIGTERM a dead pid otherwise harmlessly).
    replicas[size_t(killed)]->stop();
}
