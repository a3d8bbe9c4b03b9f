// Replicas that converge without help (issue 15): docker/local-cluster.sh starts three real
// motexd over one library directory with Debian's nginx in front. Through nginx: an upload, a
// replace and a delete; each replica is then polled directly until it serves the change, within
// the 2 s bound (10 s under sanitizers, where a replica's reload validates the file instrumented;
// the measured times are printed). Live streams opened on every replica before the replace play
// on (a replaced version keeps its streams, ARCHITECTURE.md); after the delete each ends with END
// texture_removed. A build job's URL answers on every replica. Once with inotify, once polling
// (--library-watch off --library-poll 0.5, as on a network filesystem). And 100 live streams
// through nginx survive kill -9 of one replica: each resumes on another with its cursor, frame-
// exact against an uncut reference (tests/test_failover.cpp does it for one stream, own nginx).
//
// Skipped (exit 77) without /usr/sbin/nginx or curl (local-cluster.sh needs both).
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <optional>
#include <random>
#include <thread>

#include "core/io/load_animation.h"
#include "tests/sanitized.h"
#include "tests/local_cluster.h"
#include "tests/server_harness.h"

namespace fs = std::filesystem;
using namespace motex;
using namespace motex::test;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kBound = kSanitized ? 10 : 2;

template <class F>
std::vector<double> converge(const Cluster& cl, Clock::time_point t0, F done) {
    std::vector<double> out(3, -1);
    for (int i = 0; i < 3; ++i) {
        auto c = cl.replica(i);
        while (Clock::now() - t0 < std::chrono::duration<double>(kBound + 10)) {
            if (done(c)) {
                out[size_t(i)] = std::chrono::duration<double>(Clock::now() - t0).count();
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
    }
    return out;
}

std::string version_on(httplib::Client& c, const std::string& id) {
    auto r = c.Get(("/v1/textures/" + id).c_str());
    if (!r || r->status != 200) return r ? std::to_string(r->status) : "no answer";
    return json::parse(r->body)["version"];
}

std::string str(const std::vector<uint8_t>& b) { return std::string(b.begin(), b.end()); }

void check_bound(const std::string& what, const std::vector<double>& t, const Cluster& cl) {
    const double worst = *std::max_element(t.begin(), t.end());
    WARN(what << ": replicas converged after " << t[0] << ", " << t[1] << ", " << t[2] << " s (bound " << kBound
              << " s)");
    INFO(cl.logs());
    REQUIRE(*std::min_element(t.begin(), t.end()) >= 0);
    CHECK(worst <= kBound);
}

// One live stream per replica, read on its own thread until it ends or stop is set.
struct LiveStreams {
    std::vector<StreamResult> results{3};
    std::vector<std::unique_ptr<std::atomic<size_t>>> frames;
    std::atomic<bool> stop{false};
    std::vector<std::thread> threads;
    LiveStreams(const Cluster& cl, const std::string& path) {
        {   // first on this thread: see the 100-stream case's comment on TSan and httplib's statics
            auto c = cl.replica(0);
            REQUIRE(read_stream(c, path, [](const StreamResult& r) { return !r.frames().empty(); }).status == 200);
        }
        for (int i = 0; i < 3; ++i) frames.push_back(std::make_unique<std::atomic<size_t>>(0));
        for (int i = 0; i < 3; ++i)
            threads.emplace_back([this, &cl, path, i] {
                auto c = cl.replica(i);
                results[size_t(i)] = read_stream(c, path, [this, i](const StreamResult& r) {
                    *frames[size_t(i)] = r.frames().size();
                    return stop.load();
                });
            });
    }
    void wait_frames(size_t n) {
        const auto t0 = Clock::now();
        for (auto& f : frames)
            while (*f < n && Clock::now() - t0 < std::chrono::seconds(60))
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    void join() {
        for (auto& t : threads) t.join();
        threads.clear();
    }
    ~LiveStreams() {
        stop = true;
        for (auto& t : threads) t.join();
    }
};

void upload_replace_delete(Cluster& cl, const std::string& trigger) {
    const auto v1_bytes = demo_mtex("flag", 60, 1), v2_bytes = demo_mtex("flag", 60, 2);
    auto lb = cl.nginx();

    // Upload: 201 from one replica; every replica serves it.
    auto t0 = Clock::now();
    auto put = lb.Put("/v1/textures/conv", cl.bearer(), str(v1_bytes), "application/octet-stream");
    REQUIRE(put);
    INFO(put->body);
    REQUIRE(put->status == 201);
    const std::string v1 = json::parse(put->body)["version"];
    check_bound("upload", converge(cl, t0, [&](httplib::Client& c) { return version_on(c, "conv") == v1; }), cl);

    // A live stream on every replica, then a replace through nginx.
    LiveStreams live(cl, "/v1/textures/conv/stream?seed=3&fps=30");
    live.wait_frames(3);
    std::vector<size_t> before_replace;
    for (auto& f : live.frames) before_replace.push_back(*f);
    t0 = Clock::now();
    put = lb.Put("/v1/textures/conv", cl.bearer(), str(v2_bytes), "application/octet-stream");
    REQUIRE(put);
    REQUIRE(put->status == 200);
    const std::string v2 = json::parse(put->body)["version"];
    REQUIRE(v2 != v1);
    check_bound("replace", converge(cl, t0, [&](httplib::Client& c) { return version_on(c, "conv") == v2; }), cl);
    // The old version's streams play on everywhere (as on the replica that took the upload).
    live.wait_frames(before_replace[0] + 10);
    for (int i = 0; i < 3; ++i) {
        INFO("replica " << i);
        CHECK(*live.frames[size_t(i)] >= before_replace[size_t(i)] + 5);
    }

    // Delete: 404 everywhere, and every stream ends with texture_removed.
    t0 = Clock::now();
    auto del = lb.Delete("/v1/textures/conv", cl.bearer());
    REQUIRE(del);
    REQUIRE(del->status == 200);
    check_bound("delete",
                converge(cl, t0,
                         [&](httplib::Client& c) {
                             auto r = c.Get("/v1/textures/conv");
                             return r && r->status == 404;
                         }),
                cl);
    live.join();   // each ends by itself: END texture_removed
    for (int i = 0; i < 3; ++i) {
        INFO("replica " << i << ": " << live.results[size_t(i)].error);
        const auto& r = live.results[size_t(i)];
        CHECK(r.hello()["version"] == v1);
        REQUIRE(r.end().is_object());
        CHECK(r.end()["reason"] == "texture_removed");
    }
    // Every replica reloaded by itself (the uploading one's own write reloads as unchanged).
    for (int i = 0; i < 3; ++i) {
        INFO("replica " << i);
        CHECK(cl.metric(i, "motexd_library_reloads_total{trigger=\"" + trigger + "\"}") >= 1);
        CHECK(cl.metric(i, "motexd_library_reloads_total{trigger=\"signal\"}") == 0);
        CHECK(cl.metric(i, "motexd_library_reloads_total{trigger=\"api\"}") == 0);
    }
}

}   // namespace

TEST_CASE("cluster: upload then replace then delete through nginx reach every replica (inotify)", "[cluster][server]") {
    if (!fs::exists("/usr/sbin/nginx")) skip_missing("/usr/sbin/nginx");
    if (!fs::exists("/usr/bin/curl")) skip_missing("/usr/bin/curl");
    Cluster cl("cluster-inotify");
    upload_replace_delete(cl, "watch");
}

TEST_CASE("cluster: upload then replace then delete reach every replica by polling without inotify",
          "[cluster][server]") {
    if (!fs::exists("/usr/sbin/nginx")) skip_missing("/usr/sbin/nginx");
    if (!fs::exists("/usr/bin/curl")) skip_missing("/usr/bin/curl");
    Cluster cl("cluster-poll", "MOTEXD_LIBRARY_WATCH=off MOTEXD_LIBRARY_POLL=0.5");
    upload_replace_delete(cl, "poll");
    for (int i = 0; i < 3; ++i) CHECK(cl.metric(i, "motexd_library_reloads_total{trigger=\"watch\"}") == 0);
}

TEST_CASE("cluster: a build job's URL answers on every replica", "[cluster][server]") {
    if (!fs::exists("/usr/sbin/nginx")) skip_missing("/usr/sbin/nginx");
    if (!fs::exists("/usr/bin/curl")) skip_missing("/usr/bin/curl");
    Cluster cl("cluster-jobs");
    TempDir work("cluster-jobs-input");
    save_animation(make_demo("flag", 30), (work / "objs").string());
    REQUIRE(run("cd " + work.path.string() + " && tar -cf frames.tar objs").status == 0);
    auto lb = cl.nginx();
    auto up = lb.Put("/v1/textures/built", cl.bearer(), read_text(work / "frames.tar"), "application/x-tar");
    REQUIRE(up);
    INFO(up->body);
    REQUIRE(up->status == 202);
    const std::string url = up->get_header_value("Location");
    REQUIRE(url.rfind("/v1/jobs/j-", 0) == 0);
    // At once, on every replica (the state file is written before the 202).
    for (int i = 0; i < 3; ++i) {
        auto c = cl.replica(i);
        auto j = json_of(c.Get(url.c_str()));
        INFO("replica " << i << ": " << j.dump());
        CHECK(j["texture"] == "built");
        CHECK(j["replica"].is_string());
    }
    // Done: every replica says so, and serves the texture within the bound of that.
    const auto t_end = Clock::now() + std::chrono::seconds(120);
    json done;
    while (Clock::now() < t_end) {
        auto c = cl.replica(0);
        done = json_of(c.Get(url.c_str()));
        if (done["state"] == "done" || done["state"] == "failed") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    INFO(done.dump());
    REQUIRE(done["state"] == "done");
    const auto t0 = Clock::now();
    for (int i = 0; i < 3; ++i) {
        auto c = cl.replica(i);
        CHECK(json_of(c.Get(url.c_str()))["state"] == "done");
    }
    check_bound("built texture",
                converge(cl, t0,
                         [](httplib::Client& c) {
                             auto r = c.Get("/v1/textures/built");
                             return r && r->status == 200;
                         }),
                cl);
    CHECK(fs::exists(cl.library() / ".jobs" / (url.substr(9) + ".json")));
}

namespace {

// One stream's frames across its connections (duplicates after a resume are dropped and counted).
struct Resumed {
    std::map<uint64_t, std::vector<uint8_t>> frames;
    std::optional<uint64_t> last;
    std::string cursor, error;
    uint64_t duplicates = 0, gaps = 0;
    int connections = 0;
};

void stream_through(const Cluster& cl, const std::string& path, size_t total, std::atomic<size_t>& seen, Resumed& got) {
    const auto deadline = Clock::now() + std::chrono::seconds(120);
    while (got.frames.size() < total && Clock::now() < deadline) {
        auto c = cl.nginx();
        c.set_read_timeout(10);
        proto::StreamDecoder dec;
        int status = 0;
        ++got.connections;
        c.Get(
            got.cursor.empty() ? path : path + "&cursor=" + got.cursor,
            [&](const httplib::Response& r) {
                status = r.status;
                return true;
            },
            [&](const char* data, size_t n) {
                if (status != 200) return true;
                dec.feed(data, n);
                try {
                    while (auto m = dec.next()) {
                        if (m->is(proto::MsgType::Frame)) {
                            const uint64_t idx = m->frame_header().index;
                            if (got.last && idx <= *got.last) {
                                ++got.duplicates;
                                continue;
                            }
                            if (got.last && idx != *got.last + 1) ++got.gaps;
                            got.last = idx;
                            got.frames.emplace(idx, std::move(m->payload));
                            seen = got.frames.size();
                            if (got.frames.size() >= total) return false;
                        } else if (m->is(proto::MsgType::Cursor)) {
                            got.cursor.assign(m->cursor_text());
                        } else if (m->is(proto::MsgType::End) || m->is(proto::MsgType::Error)) {
                            got.error = "ended: " + std::string(m->text());
                            return false;
                        }
                    }
                } catch (const std::exception& e) {
                    got.error = e.what();
                    return false;
                }
                return true;
            });
        if (!got.error.empty()) return;
        if (status != 200) std::this_thread::sleep_for(std::chrono::milliseconds(100));   // 502/503 or cut
    }
}

}   // namespace

TEST_CASE("cluster: 100 live streams through nginx survive kill -9 of a replica frame-exact", "[cluster][server]") {
    if (!fs::exists("/usr/sbin/nginx")) skip_missing("/usr/sbin/nginx");
    if (!fs::exists("/usr/bin/curl")) skip_missing("/usr/bin/curl");
    Cluster cl("cluster-failover");
    const size_t streams = size_t(scaled(100)), kTotal = 90, kKillAfter = 20;
    std::vector<Resumed> got(streams);
    std::vector<std::unique_ptr<std::atomic<size_t>>> seen;
    for (size_t i = 0; i < streams; ++i) seen.push_back(std::make_unique<std::atomic<size_t>>(0));
    auto path = [](size_t i) { return "/v1/textures/flag/stream?fps=30&seed=" + std::to_string(100 + i); };
    // One stream on this thread first: Debian's httplib is not instrumented, so TSan does not see
    // the guard of the function-local statics (regexes) a first response initializes, and reports
    // the threads that race to read them.
    {
        std::atomic<size_t> n{0};
        Resumed warm;
        stream_through(cl, path(streams), 2, n, warm);
        REQUIRE(warm.frames.size() == 2);
    }
    std::vector<std::thread> threads;
    for (size_t i = 0; i < streams; ++i)
        threads.emplace_back([&, i] { stream_through(cl, path(i), kTotal, *seen[i], got[i]); });

    // Once every stream is under way, kill the replica serving the most of them.
    const auto t0 = Clock::now();
    for (auto& s : seen)
        while (*s < kKillAfter && Clock::now() - t0 < std::chrono::seconds(60))
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
    int victim = 0;
    double most = -1;
    for (int i = 0; i < 3; ++i) {
        const double n = cl.metric(i, "motexd_streams_active");
        if (n > most) most = n, victim = i;
    }
    WARN("killing motexd" << victim + 1 << " (" << most << " of " << streams << " streams)");
    REQUIRE(most >= 1);
    REQUIRE(::kill(cl.replica_pid(victim), SIGKILL) == 0);
    for (auto& t : threads) t.join();

    // Uncut references from a surviving replica.
    auto ref_client = cl.replica((victim + 1) % 3);
    size_t resumed = 0, mismatched = 0;
    for (size_t i = 0; i < streams; ++i) {
        INFO("stream " << i << ": " << got[i].error << ", " << got[i].frames.size() << " frames, " << got[i].connections
                       << " connections");
        REQUIRE(got[i].error.empty());
        REQUIRE(got[i].frames.size() == kTotal);
        CHECK(got[i].gaps == 0);
        resumed += got[i].connections > 1;
        auto r = ref_client.Get(
            (std::string("/v1/textures/flag/frames?n=") + std::to_string(kTotal) + "&seed=" + std::to_string(100 + i))
                .c_str());
        REQUIRE(r);
        REQUIRE(r->status == 200);
        uint64_t expect = 0;
        for (auto& m : proto::decode_all(r->body)) {
            if (!m.is(proto::MsgType::Frame)) continue;
            auto it = got[i].frames.find(expect);
            if (it == got[i].frames.end() || m.frame_header().index != expect || it->second != m.payload) ++mismatched;
            ++expect;
        }
        CHECK(expect == kTotal);
    }
    WARN(resumed << " of " << streams << " streams resumed on another replica");
    CHECK(resumed >= 1);
    CHECK(double(resumed) >= most);   // every stream of the killed replica came back
    CHECK(mismatched == 0);
}
