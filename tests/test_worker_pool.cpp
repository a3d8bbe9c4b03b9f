// server/worker_pool.h: every job runs; a queue of jobs wakes one sleeper per free core, not one
// per job; jobs held on every awake thread do not hold the queue past the stall time; shutdown
// runs what is queued.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "server/worker_pool.h"

using namespace motex::server;
using namespace std::chrono_literals;

namespace {

template <class F>
bool eventually(F done, std::chrono::milliseconds limit = 10s) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (!done()) {
        if (std::chrono::steady_clock::now() > until) return false;
        std::this_thread::sleep_for(1ms);
    }
    return true;
}

}   // namespace

TEST_CASE("worker pool: every job from many producers runs once") {
    std::atomic<int> ran{0};
    {
        WorkerPool pool(8, 2, 2ms);
        std::vector<std::thread> producers;
        for (int p = 0; p < 4; ++p)
            producers.emplace_back([&] {
                for (int i = 0; i < 5000; ++i) pool.enqueue([&] { ran.fetch_add(1, std::memory_order_relaxed); });
            });
        for (auto& t : producers) t.join();
        pool.shutdown();   // runs what is still queued
        CHECK(ran.load() == 20000);
    }
    CHECK(ran.load() == 20000);
}

TEST_CASE("worker pool: jobs queued behind a busy worker wake no sleeper for themselves") {
    // One awake worker allowed, and a stall far beyond the test: only the first job may wake one.
    // What the jobs use outlives the pool (declared first): its destructor joins them.
    WorkerCounters counters;
    std::atomic<bool> release{false};
    std::atomic<int> ran{0};
    std::mutex m;
    std::set<std::thread::id> ran_on;
    WorkerPool pool(8, 1, std::chrono::seconds(60), &counters);
    REQUIRE(eventually([&] { return pool.awake() == 0; }));   // they start awake, find nothing, sleep
    pool.enqueue([&] {
        while (!release.load()) std::this_thread::sleep_for(1ms);
        std::lock_guard lk(m);
        ran_on.insert(std::this_thread::get_id());
    });
    REQUIRE(eventually([&] { return counters.awake_wakeups.load() == 1; }));
    for (int i = 0; i < 1000; ++i)
        pool.enqueue([&] {
            ran.fetch_add(1);
            std::lock_guard lk(m);
            ran_on.insert(std::this_thread::get_id());
        });
    // httplib's pool would have woken a sleeper for each of them.
    CHECK(counters.awake_wakeups.load() == 1);
    release = true;
    REQUIRE(eventually([&] { return ran.load() == 1000; }));
    CHECK(counters.awake_wakeups.load() == 1);
    CHECK(counters.stall_wakeups.load() == 0);
    std::lock_guard lk(m);
    CHECK(ran_on.size() == 1);   // the thread that was awake took every queued job
}

TEST_CASE("worker pool: a job queued while every awake worker is held runs after the stall") {
    WorkerCounters counters;
    std::atomic<bool> release{false};
    std::atomic<int> held{0};
    std::atomic<bool> ran{false}, ran2{false};
    WorkerPool pool(4, 2, 2ms, &counters);
    REQUIRE(eventually([&] { return pool.awake() == 0; }));
    for (int i = 0; i < 2; ++i)   // a slow client's head or body on each awake worker
        pool.enqueue([&] {
            held.fetch_add(1);
            while (!release.load()) std::this_thread::sleep_for(1ms);
        });
    REQUIRE(eventually([&] { return held.load() == 2; }));
    pool.enqueue([&] { ran = true; });
    CHECK(eventually([&] { return ran.load(); }, 5s));
    CHECK(counters.stall_wakeups.load() >= 1);
    // Still held, a second one is not stuck either.
    pool.enqueue([&] { ran2 = true; });
    CHECK(eventually([&] { return ran2.load(); }, 5s));
    release = true;
}

TEST_CASE("worker pool: shutdown runs the queued jobs, and a job enqueued after it runs on the caller") {
    std::atomic<int> ran{0};
    WorkerPool pool(2, 1, 2ms);
    for (int i = 0; i < 200; ++i)
        pool.enqueue([&] {
            std::this_thread::sleep_for(10us);
            ran.fetch_add(1);
        });
    pool.shutdown();
    CHECK(ran.load() == 200);
    const auto caller = std::this_thread::get_id();
    std::thread::id ran_on;
    pool.enqueue([&] { ran_on = std::this_thread::get_id(); });
    CHECK(ran_on == caller);
    pool.shutdown();   // twice is harmless
}
