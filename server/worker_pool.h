// The HTTP workers' thread pool: many threads, few of them woken.
//
// httplib's ThreadPool wakes a sleeping thread for every connection queued. With 64 threads and
// 2 cores, that is a futex wake and a context switch per request, often for nothing: the thread
// that just finished a request takes the queued one first, and the woken one goes back to sleep.
// Here a queued job wakes a sleeper only while fewer than `awake_target` threads (one per core)
// are awake; an awake thread takes the next job as soon as it is done with its own.
//
// Many threads are still there because a request can hold its thread for long: a slow client's
// head or body, a response under the writer gate. If every awake thread is held like that, a
// queued job must not wait for them. A monitor thread wakes one sleeper per job that has waited
// `stall` or longer. The monitor ticks only while jobs are queued or the awake target is reached,
// so an idle pool makes no wake-ups.
//
// Jobs still queued at shutdown() are run before the threads are joined, as with httplib's pool.
#pragma once
#include <chrono>
#include <condition_variable>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace motex::server {

// What /metrics shows of a pool (motexd_worker_wakeups_total).
struct WorkerCounters {
    std::atomic<uint64_t> awake_wakeups{0};   // by enqueue(): fewer than the target were awake
    std::atomic<uint64_t> stall_wakeups{0};   // by the monitor: every awake thread was held
};

class WorkerPool {
public:
    using clock = std::chrono::steady_clock;

    // `counters` may be null; it must outlive the pool.
    WorkerPool(size_t threads, size_t awake_target, clock::duration stall, WorkerCounters* counters = nullptr);
    ~WorkerPool();
    WorkerPool(const WorkerPool&) = delete;
    WorkerPool& operator=(const WorkerPool&) = delete;

    void enqueue(std::function<void()> job);
    // Runs what is queued, then joins every thread. A job enqueued later runs on the caller.
    void shutdown();
    // Threads awake now (in a job or looking for one), for tests.
    size_t awake() const;

private:
    struct Job {
        std::function<void()> fn;
        clock::time_point since;
    };

    void work();
    void monitor();
    // One sleeper more is woken, if there is one not already being woken; `count` (may be null)
    // counts it. Under m_.
    bool wake_one(std::atomic<uint64_t>* count);

    const size_t target_;
    const clock::duration stall_;
    WorkerCounters* counters_;
    mutable std::mutex m_;
    std::condition_variable workers_cv_;
    std::condition_variable monitor_cv_;
    std::deque<Job> jobs_;
    size_t threads_ = 0;   // worker threads started
    size_t awake_ = 0;     // worker threads not asleep: in a job, or looking for the next
    size_t wakes_ = 0;     // wake-ups granted, not yet taken by a sleeper
    bool monitor_ticking_ = false;
    bool stop_ = false;
    std::vector<std::thread> pool_;
    std::thread monitor_;
};

}   // namespace motex::server
