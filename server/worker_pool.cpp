#include "server/worker_pool.h"

#include <algorithm>
#include <cassert>

namespace motex::server {

WorkerPool::WorkerPool(size_t threads, size_t awake_target, clock::duration stall, WorkerCounters* counters)
    : target_(std::max<size_t>(1, awake_target)),
      stall_(std::max<clock::duration>(stall, std::chrono::microseconds(100))),
      counters_(counters) {
    threads = std::max<size_t>(1, threads);
    {
        std::lock_guard<std::mutex> lk(m_);
        threads_ = threads;
        awake_ = threads;   // each starts awake, finds nothing queued and goes to sleep
    }
    pool_.reserve(threads);
    for (size_t i = 0; i < threads; ++i) pool_.emplace_back([this] { work(); });
    monitor_ = std::thread([this] { monitor(); });
}

WorkerPool::~WorkerPool() { shutdown(); }

void WorkerPool::enqueue(std::function<void()> job) {
    std::unique_lock<std::mutex> lk(m_);
    if (stop_) {   // no thread will take it: run it here rather than drop what it holds (a socket)
        lk.unlock();
        job();
        return;
    }
    jobs_.push_back({std::move(job), clock::now()});
    if (awake_ + wakes_ < target_)
        wake_one(counters_ ? &counters_->awake_wakeups : nullptr);
    else if (!monitor_ticking_)
        monitor_cv_.notify_one();   // every awake thread may be held: watch for a stall
}

bool WorkerPool::wake_one(std::atomic<uint64_t>* count) {
    assert(awake_ <= threads_);
    if (threads_ - awake_ <= wakes_) return false;   // every sleeper is being woken already
    ++wakes_;
    if (count) count->fetch_add(1, std::memory_order_relaxed);
    workers_cv_.notify_one();
    return true;
}

void WorkerPool::work() {
    std::unique_lock<std::mutex> lk(m_);
    for (;;) {
        if (!jobs_.empty()) {
            {
                Job j = std::move(jobs_.front());
                jobs_.pop_front();
                lk.unlock();
                j.fn();
            }   // what the job captured goes before the lock is taken again
            lk.lock();
            continue;
        }
        if (stop_) break;
        --awake_;
        workers_cv_.wait(lk, [this] { return wakes_ > 0 || stop_; });
        if (wakes_ > 0) --wakes_;
        ++awake_;
    }
    --awake_;
}

void WorkerPool::monitor() {
    std::unique_lock<std::mutex> lk(m_);
    while (!stop_) {
        // Nothing queued and room for more awake threads: enqueue() wakes a sleeper itself.
        if (jobs_.empty() && awake_ + wakes_ < target_) {
            monitor_ticking_ = false;
            monitor_cv_.wait(lk);
            continue;
        }
        monitor_ticking_ = true;
        // A sleeper per job that has waited `stall`, beyond the sleepers being woken already.
        const auto now = clock::now();
        size_t stalled = 0;
        for (const Job& j : jobs_) {
            if (now - j.since < stall_) break;   // jobs are queued in order of arrival
            ++stalled;
        }
        while (stalled > wakes_ && wake_one(counters_ ? &counters_->stall_wakeups : nullptr)) {}
        monitor_cv_.wait_for(lk, stall_);
    }
}

void WorkerPool::shutdown() {
    {
        std::lock_guard<std::mutex> lk(m_);
        if (stop_) return;
        stop_ = true;
    }
    workers_cv_.notify_all();
    monitor_cv_.notify_all();
    for (std::thread& t : pool_) t.join();
    monitor_.join();
}

size_t WorkerPool::awake() const {
    std::lock_guard<std::mutex> lk(m_);
    return awake_;
}

}   // namespace motex::server
