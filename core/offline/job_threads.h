// The threads of one offline job (the cost matrix, encoding the frames): the caller's thread is
// one of them; the first exception a worker throws, or a cancel, stops all of them and is what
// the job ends with.
#pragma once
#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "core/offline/progress.h"

namespace motex {

class JobThreads {
public:
    // threads <= 0: one per hardware thread.
    explicit JobThreads(int threads)
        : count_(threads > 0 ? unsigned(threads) : std::max(1u, std::thread::hardware_concurrency())) {}

    unsigned count() const { return count_; }

    // Workers poll this between work items.
    bool stopped() const { return stop_.load(std::memory_order_relaxed); }
    // Records the first failure (later ones are dropped) and stops the job.
    void fail(std::exception_ptr e) {
        std::lock_guard lock(mutex_);
        if (!error_) error_ = e;
        stop_ = true;
    }
    // A progress callback said stop: the job ends with Cancelled (unless a worker failed).
    void cancel() {
        cancelled_ = true;
        stop_ = true;
    }

    // Runs work() on count() threads and returns when all have; then rethrows the first failure,
    // or throws Cancelled. An exception out of work() is a failure like fail()'s (one escaping a
    // std::thread would end the process).
    template <class Work>
    void run(Work&& work) {
        auto guarded = [&] {
            try {
                work();
            } catch (...) {
                fail(std::current_exception());
            }
        };
        std::vector<std::thread> pool;
        for (unsigned i = 1; i < count_; ++i) pool.emplace_back(guarded);
        guarded();
        for (auto& t : pool) t.join();
        if (error_) std::rethrow_exception(error_);
        if (cancelled_) throw Cancelled();
    }

private:
    const unsigned count_;
    std::atomic<bool> stop_{false}, cancelled_{false};
    std::mutex mutex_;   // error_
    std::exception_ptr error_;
};

}   // namespace motex
