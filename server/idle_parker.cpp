#include "server/idle_parker.h"
#include "server/connection_count.h"

#include <stdexcept>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <unistd.h>

namespace motex::server {

IdleParker::IdleParker(Resume resume, std::atomic<int64_t>* gauge) : resume_(std::move(resume)), gauge_(gauge) {
    epoll_ = ::epoll_create1(EPOLL_CLOEXEC);
    wake_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (epoll_ < 0 || wake_ < 0) throw std::runtime_error("idle parker: cannot create epoll/eventfd");
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.fd = wake_;
    ::epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &ev);
    thread_ = std::thread([this] { run(); });
}

IdleParker::~IdleParker() {
    stop();
    ::close(wake_);
    ::close(epoll_);
}

bool IdleParker::park(int sock, size_t served, clock::time_point deadline) {
    // Registered before the entry exists and outside the lock (pacers park while the thread takes
    // events; a syscall under the lock made them queue on it). An event that comes first finds no
    // entry and is skipped; epoll is level-triggered, so it comes again once the entry is in.
    epoll_event ev{};
    ev.events = EPOLLIN | EPOLLRDHUP;
    ev.data.fd = sock;
    if (::epoll_ctl(epoll_, EPOLL_CTL_ADD, sock, &ev) != 0) {
        close_connection(sock);
        return false;
    }
    std::unique_lock lock(mu_);
    if (stopped_) {
        lock.unlock();
        ::epoll_ctl(epoll_, EPOLL_CTL_DEL, sock, nullptr);
        close_connection(sock);
        return false;
    }
    // The thread sleeps until the earliest deadline it knew of: wake it only when this one is
    // earlier (rare: deadlines are now + the idle timeout, so they mostly come in order).
    const bool wake = deadlines_.empty() || deadline < deadlines_.top().at;
    const uint64_t generation = ++generation_;
    parked_[sock] = Parked{served, deadline, generation};
    deadlines_.push(Deadline{deadline, sock, generation});
    count();
    lock.unlock();
    if (wake) {
        const uint64_t one = 1;
        [[maybe_unused]] ssize_t w = ::write(wake_, &one, sizeof one);
    }
    return true;
}

size_t IdleParker::parked() const {
    std::lock_guard lock(mu_);
    return parked_.size();
}

int IdleParker::next_timeout_ms(clock::time_point now) const {
    if (deadlines_.empty()) return -1;
    const auto at = deadlines_.top().at;
    if (at <= now) return 0;
    return int(std::chrono::ceil<std::chrono::milliseconds>(at - now).count());
}

void IdleParker::close_expired(clock::time_point now) {
    std::vector<int> expired;
    {
        std::lock_guard lock(mu_);
        while (!deadlines_.empty() && deadlines_.top().at <= now) {
            const Deadline d = deadlines_.top();
            deadlines_.pop();
            auto it = parked_.find(d.sock);
            if (it == parked_.end() || it->second.generation != d.generation) continue;   // resumed since
            parked_.erase(it);
            expired.push_back(d.sock);
        }
        count();
    }
    for (int s : expired) close_connection(s);   // closing it takes it out of the epoll set
}

void IdleParker::run() {
    epoll_event events[256];
    for (;;) {
        int timeout;
        {
            std::lock_guard lock(mu_);
            if (stopped_) break;
            timeout = next_timeout_ms(clock::now());
        }
        const int n = ::epoll_wait(epoll_, events, 256, timeout);
        for (int i = 0; i < n; ++i) {
            const int s = events[i].data.fd;
            if (s == wake_) {
                uint64_t v;
                [[maybe_unused]] ssize_t r = ::read(wake_, &v, sizeof v);
                continue;
            }
            size_t served = 0;
            {
                std::lock_guard lock(mu_);
                auto it = parked_.find(s);
                if (it == parked_.end()) continue;
                served = it->second.served;
                parked_.erase(it);
                count();
            }
            // Out of the set before anyone else owns the socket (a pacer may park it again).
            ::epoll_ctl(epoll_, EPOLL_CTL_DEL, s, nullptr);
            // Bytes (perhaps followed by the peer's FIN) go to a worker, which reads the request or
            // the end; an error or a hang-up with nothing to read is closed here.
            const uint32_t e = events[i].events;
            if ((e & EPOLLIN) && !(e & EPOLLERR))
                resume_(s, served);
            else
                close_connection(s);
        }
        close_expired(clock::now());
    }
}

void IdleParker::stop() {
    {
        std::lock_guard lock(mu_);
        if (stopped_ && !thread_.joinable()) return;
        stopped_ = true;
    }
    const uint64_t one = 1;
    [[maybe_unused]] ssize_t w = ::write(wake_, &one, sizeof one);
    if (thread_.joinable()) thread_.join();
    std::lock_guard lock(mu_);
    for (auto& [s, p] : parked_) close_connection(s);
    parked_.clear();
    deadlines_ = {};
    count();
}

}   // namespace motex::server
