// Job states shared through the library (server/job_store.h, server/jobs.h): the reporter
// writes DIR/.jobs/<id>.json on every change, another process reads it, a stale heartbeat reads
// as failed, hostile files are clean errors (in the store and over HTTP), old files are pruned.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <thread>

#include "server/job_store.h"
#include "server/jobs.h"
#include "tests/server_harness.h"

namespace fs = std::filesystem;
using namespace motex;
using namespace motex::server;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

void quiet(const std::string&) {}

// Polls `f` up to 10 s (a timeout, not a timing check).
template <class F>
bool eventually(F f) {
    const auto t0 = Clock::now();
    while (Clock::now() - t0 < std::chrono::seconds(10)) {
        if (f()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return f();
}

json valid_state(const std::string& id) {
    return {{"id", id},
            {"texture", "t"},
            {"state", "running"},
            {"stage", "build"},
            {"progress", 0.5},
            {"error", nullptr},
            {"replica", "other-host/42"},
            {"updated_at", double(std::time(nullptr))}};
}

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary | std::ios::trunc) << s; }

const std::string kId = "j-0123456789abcdef01234567";

}   // namespace

TEST_CASE("jobs: every state change reaches the shared file, which another store reads", "[jobs]") {
    test::TempDir dir("jobs_shared");
    const fs::path states = dir / ".jobs";
    JobStore other(states, quiet);   // another replica's view of the same folder
    std::mutex m;
    std::condition_variable cv;
    bool go = false;
    std::string id;
    {
        JobQueue q(1, quiet, states);
        auto job = q.submit("tex", [&](Job& j) {
            j.set_stage("build", 0.4);
            std::unique_lock lock(m);
            cv.wait(lock, [&] { return go; });
        });
        id = job->id();
        CHECK(valid_job_id(id));
        // Written before submit returns: any replica answers the job URL at once.
        auto first = other.read(id);
        REQUIRE(first);
        CHECK((*first)["texture"] == "tex");
        CHECK(eventually([&] {
            auto j = other.read(id);
            return j && (*j)["state"] == "running" && (*j)["progress"] == 0.4;
        }));
        CHECK((*other.read(id))["replica"] == other.replica());   // same host and pid here
        {
            std::lock_guard lock(m);
            go = true;
        }
        cv.notify_all();
        CHECK(eventually([&] { return (*other.read(id))["state"] == "done"; }));
        CHECK((*q.lookup(id))["state"] == "done");
    }
    // The queue is gone (a restarted replica): the file still answers.
    JobQueue fresh(1, quiet, states);
    auto j = fresh.lookup(id);
    REQUIRE(j);
    CHECK((*j)["state"] == "done");
    CHECK((*j)["progress"] == 1.0);
    CHECK_FALSE(fresh.lookup("j-000000000000000000000000"));
    CHECK_FALSE(fresh.lookup("../../etc/passwd"));   // only j-<24 hex> names are ever read
}

TEST_CASE("jobs: a job whose replica stopped reporting reads as failed and stale", "[jobs]") {
    test::TempDir dir("jobs_stale");
    JobStore store(dir / ".jobs", quiet);
    fs::create_directories(dir / ".jobs");   // as another replica's first job would
    json s = valid_state(kId);
    s["updated_at"] = double(std::time(nullptr)) - double(kStale.count()) - 5;
    write_text(dir / ".jobs" / (kId + ".json"), s.dump());
    auto j = store.read(kId);
    REQUIRE(j);
    CHECK((*j)["state"] == "failed");
    CHECK((*j)["stale"] == true);
    CHECK((*j)["error"].get<std::string>().find("other-host/42") != std::string::npos);
    // A finished job never goes stale.
    s["state"] = "done";
    write_text(dir / ".jobs" / (kId + ".json"), s.dump());
    CHECK((*store.read(kId))["state"] == "done");
}

TEST_CASE("jobs: hostile state files are JobFileError, never a crash or a hang", "[jobs]") {
    test::TempDir dir("jobs_hostile");
    JobStore store(dir / ".jobs", quiet);
    fs::create_directories(dir / ".jobs");   // as another replica's first job would
    const fs::path p = dir / ".jobs" / (kId + ".json");
    auto bad = [&](const std::string& text) {
        fs::remove(p);
        write_text(p, text);
        INFO(text.substr(0, 200));
        CHECK_THROWS_AS(store.read(kId), JobFileError);
    };
    bad("");
    bad("{not json");
    bad("[1,2,3]");
    bad(std::string(kMaxJobFileBytes + 10, ' ') + "{}");
    json s = valid_state(kId);
    for (auto [field, value] : std::vector<std::pair<std::string, json>>{{"id", "j-ffffffffffffffffffffffff"},
                                                                         {"state", "exploded"},
                                                                         {"progress", 7},
                                                                         {"progress", "half"},
                                                                         {"stage", 3},
                                                                         {"error", json::array()},
                                                                         {"updated_at", "yesterday"},
                                                                         {"texture", nullptr}}) {
        json t = s;
        t[field] = value;
        bad(t.dump());
    }
    // A FIFO (open would block), a directory and a symlink under the job's name.
    fs::remove(p);
    REQUIRE(::mkfifo(p.c_str(), 0644) == 0);
    CHECK_THROWS_AS(store.read(kId), JobFileError);
    fs::remove(p);
    fs::create_directory(p);
    CHECK_THROWS_AS(store.read(kId), JobFileError);
    fs::remove(p);
    write_text(dir / "elsewhere.json", s.dump());
    fs::create_symlink(dir / "elsewhere.json", p);
    CHECK_THROWS_AS(store.read(kId), JobFileError);
}

TEST_CASE("jobs: old state files and leftover temp files are pruned, the count is bounded", "[jobs]") {
    test::TempDir dir("jobs_prune");
    const fs::path d = dir / ".jobs";
    JobStore store(d, quiet);
    fs::create_directories(d);
    const auto old = fs::file_time_type::clock::now() - kKeepFinished - std::chrono::hours(1);
    char name[32];
    for (size_t i = 0; i < kMaxFiles + 10; ++i) {
        std::snprintf(name, sizeof name, "j-%024zx.json", i);
        write_text(d / name, "{}");
        // The first 5 are a day old; the rest are ordered by age (file 5 oldest).
        fs::last_write_time(d / name, i < 5 ? old : fs::file_time_type::clock::now() - std::chrono::seconds(5000 - i));
    }
    write_text(d / (kId + ".json.tmp-abc123"), "{");
    fs::last_write_time(d / (kId + ".json.tmp-abc123"), old);
    write_text(d / "notes.txt", "an operator's file is left alone");
    CHECK(store.prune() == 5 + 5 + 1);   // 5 a day old, 5 oldest over kMaxFiles, the temp file
    size_t left = 0;
    for (auto& e : fs::directory_iterator(d)) left += e.path().extension() == ".json";
    CHECK(left == kMaxFiles);
    CHECK_FALSE(fs::exists(d / "j-000000000000000000000009.json"));
    CHECK(fs::exists(d / "j-00000000000000000000000a.json"));
    CHECK(fs::exists(d / "notes.txt"));
}

TEST_CASE("jobs: GET /v1/jobs answers another replica's job from the shared file, a bad file is a JSON 500",
          "[jobs][server]") {
    test::ServerLibrary fx("jobs_http");
    fs::create_directories(fx.lib / ".jobs");
    test::Motexd d(fx.lib);
    auto c = d.client();
    write_text(fx.lib / ".jobs" / (kId + ".json"), valid_state(kId).dump());
    auto j = test::json_of(c.Get(("/v1/jobs/" + kId).c_str()));
    CHECK(j["state"] == "running");
    CHECK(j["replica"] == "other-host/42");
    write_text(fx.lib / ".jobs" / (kId + ".json"), "{\"id\": 1");
    test::check_error(c.Get(("/v1/jobs/" + kId).c_str()), 500);
    fs::remove(fx.lib / ".jobs" / (kId + ".json"));
    REQUIRE(::mkfifo((fx.lib / ".jobs" / (kId + ".json")).c_str(), 0644) == 0);
    test::check_error(c.Get(("/v1/jobs/" + kId).c_str()), 500);
    test::check_error(c.Get("/v1/jobs/j-ffffffffffffffffffffffff"), 404);
    CHECK(c.Get("/readyz")->status == 200);   // still serving
}
