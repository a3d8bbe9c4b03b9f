// Idle keep-alive connections wait here instead of on an HTTP worker thread.
//
// Between two requests a keep-alive connection has nothing to do, yet in cpp-httplib's model it
// holds a pool thread until its next request or its idle timeout. Here one epoll thread watches
// every idle connection; when bytes of its next request arrive it goes back to the worker pool
// (`resume`), when its idle timeout passes or the server stops it is closed. So idle clients (a
// slowloris that opens connections and sends nothing, or 1,000 keep-alive clients between
// requests) cost a file descriptor and ~100 bytes, not a thread, and the pool can be small.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstddef>
#include <functional>
#include <mutex>
#include <queue>
#include <thread>
#include <unordered_map>
#include <vector>

namespace motex::server {

class IdleParker {
public:
    using clock = std::chrono::steady_clock;
    // Gives a connection whose next request is arriving back to the workers: its socket and the
    // number of requests it has already served (for the keep-alive request limit).
    using Resume = std::function<void(int sock, size_t served)>;

    // `gauge` (may be null) follows the number parked, for /metrics.
    explicit IdleParker(Resume resume, std::atomic<int64_t>* gauge = nullptr);
    ~IdleParker();   // stop()
    IdleParker(const IdleParker&) = delete;
    IdleParker& operator=(const IdleParker&) = delete;

    // Takes `sock` (closed on every path): resumed when readable, closed at `deadline`. False once
    // stopped; the socket is then closed here.
    bool park(int sock, size_t served, clock::time_point deadline);
    // Closes every parked connection and joins the thread; later park() calls close at once.
    void stop();
    size_t parked() const;

private:
    struct Parked {
        size_t served;
        clock::time_point deadline;
        uint64_t generation;   // tells a live heap entry from one left by an earlier use of the fd
    };
    struct Deadline {
        clock::time_point at;
        int sock;
        uint64_t generation;
        bool operator>(const Deadline& o) const { return at > o.at; }
    };

    void run();
    void close_expired(clock::time_point now);
    int next_timeout_ms(clock::time_point now) const;

    void count() {
        if (gauge_) gauge_->store(int64_t(parked_.size()), std::memory_order_relaxed);
    }

    Resume resume_;
    std::atomic<int64_t>* gauge_;
    int epoll_ = -1, wake_ = -1;
    mutable std::mutex mu_;
    std::unordered_map<int, Parked> parked_;
    std::priority_queue<Deadline, std::vector<Deadline>, std::greater<>> deadlines_;
    uint64_t generation_ = 0;
    bool stopped_ = false;
    std::thread thread_;
};

}   // namespace motex::server
