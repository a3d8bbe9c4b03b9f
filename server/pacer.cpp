#include "server/pacer.h"
#include "server/connection_count.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <queue>
#include <type_traits>
#include <stdexcept>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <unistd.h>
#include <unordered_map>

#include "server/metrics.h"
#include "server/pacer_body.h"
#include "server/pacer_stream.h"
#include "server/writer_gate.h"

namespace motex::server {

using clock_type = std::chrono::steady_clock;

namespace {

// Slots the writer gate hands to a pacer's bodies, from whichever thread releases one. Shared
// with the gate's callbacks, which may outlive the pacer: a slot granted after it closed goes
// straight back.
struct GrantBox {
    std::mutex mutex;
    std::vector<uint64_t> ids;   // bodies granted a slot since the loop last looked
    bool closed = false;
    int wake = -1;
    WriterGate* gate = nullptr;

    void grant(uint64_t id) {
        {
            std::lock_guard lock(mutex);
            if (!closed) {
                ids.push_back(id);
                uint64_t one = 1;
                [[maybe_unused]] ssize_t n = ::write(wake, &one, sizeof one);
                return;
            }
        }
        gate->release();
    }
};

}   // namespace

// One pacer thread: an epoll loop over its streams' sockets and a heap of their deadlines.
class Pacer {
public:
    Pacer(size_t index, const PacerOptions& o, Metrics& metrics, Shutdown& shutdown,
          std::function<void(const std::string&)> log, const std::function<void(int, size_t)>& hand_back)
        : index_(index),
          options_(o),
          metrics_(metrics),
          shutdown_(shutdown),
          log_(std::move(log)),
          hand_back_(hand_back),
          grants_(std::make_shared<GrantBox>()) {
        ep_ = ::epoll_create1(EPOLL_CLOEXEC);
        wake_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
        if (ep_ < 0 || wake_ < 0) throw std::runtime_error(std::string("pacer: epoll/eventfd: ") + strerror(errno));
        grants_->wake = wake_;
        grants_->gate = o.writers;
        epoll_event ev{};
        ev.events = EPOLLIN;
        ev.data.u64 = kWakeId;
        ::epoll_ctl(ep_, EPOLL_CTL_ADD, wake_, &ev);
        thread_ = std::thread([this] { run(); });
    }
    ~Pacer() {
        stop();
        {
            std::lock_guard lock(grants_->mutex);
            grants_->closed = true;
        }
        ::close(ep_);
        ::close(wake_);
    }

    void adopt(int fd, std::shared_ptr<const StreamPlan> plan, ConnectionContext conn) {
        arrive({fd, std::move(plan), {}, std::move(conn)});
    }
    void adopt_body(int fd, DetachedBody body, ConnectionContext conn) {
        arrive({fd, nullptr, std::move(body), std::move(conn)});
    }

    void stop() {
        {
            std::lock_guard lock(mutex_);
            if (stopped_) return;
            stopped_ = true;
        }
        wake();
        if (thread_.joinable()) thread_.join();
    }

private:
    static constexpr uint64_t kWakeId = 0;
    struct Arrival {
        int fd;
        std::shared_ptr<const StreamPlan> plan;   // a live stream, or
        DetachedBody body;                        // a frames body
        ConnectionContext conn;
    };
    // A live stream or a frames body.
    struct Tracked {
        std::unique_ptr<PacedStream> stream;
        std::unique_ptr<PacedBody> body;
        bool watching_out = false;                                          // EPOLLOUT registered
        clock_type::time_point scheduled = clock_type::time_point::max();   // a body's entry in the heap

        int fd() const { return stream ? stream->fd() : body->fd(); }
        bool done() const { return stream ? stream->done() : body->done(); }
        bool wants_write() const { return stream ? stream->wants_write() : body->wants_write(); }
        clock_type::time_point due() const { return stream ? stream->due() : body->due(); }
        void abort() { stream ? stream->abort() : body->abort(); }
    };
    struct Due {
        clock_type::time_point when;
        uint64_t id;
        bool operator>(const Due& o) const { return when > o.when; }
    };

    void arrive(Arrival a) {
        {
            std::lock_guard lock(mutex_);
            if (stopped_) {   // too late: close it here (its slot and claim go with the plan or body)
                close_connection(a.fd);
                return;
            }
            inbox_.push_back(std::move(a));
        }
        wake();
    }

    void wake() {
        uint64_t one = 1;
        [[maybe_unused]] ssize_t n = ::write(wake_, &one, sizeof one);
    }

    // Runs `f` on a stream or body, logging what it throws (a player's error ends only its own
    // response): as on a worker (frames_response.cpp), after the head an error can only be
    // logged and end the response.
    template <class T, class F>
    void guarded(T& s, F f) {
        try {
            f();
        } catch (const std::exception& e) {
            log_(std::string(std::is_same_v<T, PacedBody> ? "frames body" : "stream") + " error: " + e.what());
            s.abort();
        }
    }

    void take_arrivals(clock_type::time_point now) {
        std::vector<Arrival> got;
        {
            std::lock_guard lock(mutex_);
            got.swap(inbox_);
        }
        for (Arrival& a : got) {
            const int fd = a.fd;
            const uint64_t id = next_id_++;
            if (!a.plan) {
                take_body(id, a, now);
                continue;
            }
            ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
            auto s = std::make_unique<PacedStream>(fd, std::move(a.plan), std::move(a.conn), metrics_,
                                                   metrics_.pacer(index_).frame_lateness, options_.send_budget, now);
            epoll_event ev{};
            ev.events = EPOLLIN | EPOLLRDHUP;
            ev.data.u64 = id;
            if (::epoll_ctl(ep_, EPOLL_CTL_ADD, fd, &ev) != 0) continue;   // s closes the socket
            heap_.push({now, id});
            streams_.emplace(id, Tracked{std::move(s), nullptr});
            ++metrics_.pacer(index_).streams;
        }
    }

    // A frames body: watched for hang-ups only (EPOLLIN is left alone: bytes a keep-alive client
    // sends next belong to its next request, read once the connection is handed back). Its socket
    // stays in blocking mode: every send here is MSG_DONTWAIT, and the worker it goes back to
    // expects blocking reads (two fcntl() each way saved per body).
    void take_body(uint64_t id, Arrival& a, clock_type::time_point now) {
        auto granted = [box = grants_, id] { box->grant(id); };
        auto b = std::make_unique<PacedBody>(a.fd, std::move(a.body), std::move(a.conn), metrics_, options_.writers,
                                             std::move(granted), drain_, now);
        if (ended_for_shutdown_) b->stop_by(now + drain_);
        epoll_event ev{};
        ev.events = EPOLLRDHUP;
        ev.data.u64 = id;
        if (::epoll_ctl(ep_, EPOLL_CTL_ADD, a.fd, &ev) != 0) return;   // b closes the socket
        auto [it, inserted] = streams_.emplace(id, Tracked{nullptr, std::move(b)});
        ++metrics_.pacer(index_).bodies;
        settle(id, it->second);
    }

    void take_grants(clock_type::time_point now) {
        std::vector<uint64_t> ids;
        {
            std::lock_guard lock(grants_->mutex);
            ids.swap(grants_->ids);
        }
        for (uint64_t id : ids) {
            Tracked* t = find(id);
            if (!t || !t->body) {   // gone while it queued: the slot goes on
                options_.writers->release();
                continue;
            }
            guarded(*t->body, [&] { t->body->on_granted(now); });
            settle(id, *t);
        }
    }

    // After any step: forget a finished stream or body (a keep-alive body's connection goes
    // back to the HTTP server), follow whether it waits for EPOLLOUT, keep a body's deadline in
    // the heap.
    void settle(uint64_t id, Tracked& t) {
        if (t.done()) {
            ::epoll_ctl(ep_, EPOLL_CTL_DEL, t.fd(), nullptr);
            int back = -1;
            size_t served = 0;
            if (t.body && t.body->given_back() && hand_back_) {
                served = t.body->served();
                back = t.body->take_fd();
            }
            --(t.stream ? metrics_.pacer(index_).streams : metrics_.pacer(index_).bodies);
            streams_.erase(id);   // closes the socket, logs the request, releases slot and claim
            if (back >= 0) hand_back_(back, served);
            return;
        }
        bool& out = t.watching_out;
        if (out != t.wants_write()) {
            out = t.wants_write();
            epoll_event ev{};
            ev.events = (t.stream ? EPOLLIN : 0u) | EPOLLRDHUP | (out ? EPOLLOUT : 0u);
            ev.data.u64 = id;
            ::epoll_ctl(ep_, EPOLL_CTL_MOD, t.fd(), &ev);
        }
        if (t.body) {
            const auto due = t.body->due();
            if (due != t.scheduled && due != clock_type::time_point::max()) heap_.push({due, id});
            t.scheduled = due;
        }
    }

    // epoll_pwait2 (Linux 5.11+) sleeps to the microsecond; epoll_wait only to the millisecond,
    // rounded up so a frame is never early.
    int wait_events(std::vector<epoll_event>& events, std::chrono::nanoseconds wait) {
        if (have_pwait2_) {
            timespec ts{time_t(wait.count() / 1000000000), long(wait.count() % 1000000000)};
            const int n = ::epoll_pwait2(ep_, events.data(), int(events.size()), &ts, nullptr);
            if (n >= 0 || errno != ENOSYS) return n;
            have_pwait2_ = false;
        }
        return ::epoll_wait(ep_, events.data(), int(events.size()), int((wait.count() + 999999) / 1000000));
    }

    Tracked* find(uint64_t id) {
        auto it = streams_.find(id);
        return it == streams_.end() ? nullptr : &it->second;
    }

    void run() {
        const auto drain = drain_;
        std::vector<epoll_event> events(512);
        for (;;) {
            {
                std::lock_guard lock(mutex_);
                if (stopped_) break;
            }
            auto now = clock_type::now();
            // Sleep until the next deadline, at most 100 ms so shutdown is noticed.
            auto wait = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::milliseconds(100));
            if (!heap_.empty())
                wait = std::clamp(std::chrono::duration_cast<std::chrono::nanoseconds>(heap_.top().when - now),
                                  std::chrono::nanoseconds(0), wait);
            const int n = wait_events(events, wait);
            now = clock_type::now();
            for (int i = 0; i < n; ++i) {
                const uint64_t id = events[size_t(i)].data.u64;
                const uint32_t what = events[size_t(i)].events;
                if (id == kWakeId) {
                    uint64_t v;
                    [[maybe_unused]] ssize_t r = ::read(wake_, &v, sizeof v);
                    continue;
                }
                Tracked* t = find(id);
                if (!t) continue;
                if (what & (EPOLLERR | EPOLLHUP)) {
                    t->abort();   // reset or both directions shut: nothing more can be written
                } else if (PacedStream* s = t->stream.get()) {
                    if (what & (EPOLLIN | EPOLLRDHUP)) s->on_readable();
                    if ((what & EPOLLOUT) && !s->done()) s->on_writable();
                } else {
                    PacedBody* b = t->body.get();
                    if (what & EPOLLRDHUP) b->on_peer_closed();
                    if (what & EPOLLOUT) guarded(*b, [&] { b->on_writable(now); });
                }
                settle(id, *t);
            }
            take_arrivals(now);
            if (options_.writers) take_grants(now);
            const bool stopping = shutdown_.stopping();
            if (stopping && !ended_for_shutdown_) {
                // END "shutdown" with its cursor on every stream at once; each then closes when
                // drained or after the drain time. A body under way gets the drain time to finish
                // (its length is in its head), and its connection is closed after it.
                ended_for_shutdown_ = true;
                std::vector<uint64_t> ids;
                for (auto& [id, t] : streams_) ids.push_back(id);
                for (uint64_t id : ids) {
                    Tracked* t = find(id);
                    if (PacedStream* s = t->stream.get()) {
                        guarded(*s, [&] { s->end(proto::kEndShutdown, now, drain); });
                        heap_.push({s->due(), id});
                    } else {
                        t->body->stop_by(now + drain);
                    }
                    settle(id, *t);
                }
            }
            // Every stream whose deadline passed, earliest first, one frame each per turn: a
            // stream catching up goes back in the heap after the turn, so it cannot hold the
            // others or the socket events. `now` is read again every 64 frames.
            std::vector<uint8_t>& scratch = scratch_;
            again_.clear();
            int since_clock = 0;
            while (!heap_.empty() && heap_.top().when <= now) {
                const Due d = heap_.top();
                heap_.pop();
                Tracked* t = find(d.id);
                if (!t || t->due() != d.when) continue;   // gone, or a stale entry
                if (PacedBody* b = t->body.get()) {
                    t->scheduled = clock_type::time_point::max();   // this entry is used up
                    guarded(*b, [&] { b->on_due(now); });
                    // settle() re-schedules it, after the turn if it is due again at once
                    if (!b->done() && b->due() <= now) {
                        again_.push_back({b->due(), d.id});
                        t->scheduled = b->due();
                    }
                    settle(d.id, *t);
                    continue;
                }
                PacedStream* s = t->stream.get();
                guarded(*s, [&] { s->on_due(now, stopping, scratch, drain); });
                if (!s->done()) again_.push_back({s->due(), d.id});
                settle(d.id, *t);
                if (++since_clock == 64) {
                    since_clock = 0;
                    now = clock_type::now();
                }
            }
            for (const Due& d : again_) heap_.push(d);
            // Keep the scratch buffer from growing without bound after one huge frame.
            if (scratch_.capacity() > (size_t(4) << 20)) std::vector<uint8_t>().swap(scratch_);
        }
        // Stopped: whatever is left is closed (sockets, log lines, slots, claims).
        for (auto& [id, t] : streams_) {
            ::epoll_ctl(ep_, EPOLL_CTL_DEL, t.fd(), nullptr);
            --(t.stream ? metrics_.pacer(index_).streams : metrics_.pacer(index_).bodies);
        }
        streams_.clear();
        std::vector<Arrival> late;
        {
            std::lock_guard lock(mutex_);
            late.swap(inbox_);
        }
        for (Arrival& a : late) close_connection(a.fd);
    }

    const size_t index_;
    const PacerOptions options_;
    Metrics& metrics_;
    Shutdown& shutdown_;
    std::function<void(const std::string&)> log_;
    const std::function<void(int, size_t)>& hand_back_;   // the pool's, set before serving
    std::shared_ptr<GrantBox> grants_;
    // A stream's END and a body's last bytes get this long once ending (--write-timeout).
    const clock_type::duration drain_ =
        std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(options_.drain_seconds));
    bool ended_for_shutdown_ = false;   // END "shutdown" queued on every stream (bodies stop by drain_)
    int ep_ = -1, wake_ = -1;

    std::mutex mutex_;   // inbox_ and stopped_
    std::vector<Arrival> inbox_;
    bool stopped_ = false;

    // Owned by the thread.
    std::unordered_map<uint64_t, Tracked> streams_;
    std::priority_queue<Due, std::vector<Due>, std::greater<Due>> heap_;
    std::vector<uint8_t> scratch_;
    std::vector<Due> again_;   // re-scheduled during a turn, pushed after it
    uint64_t next_id_ = 1;
    bool have_pwait2_ = true;
    std::thread thread_;   // last: started once everything above exists
};

PacerPool::PacerPool(const PacerOptions& options, Metrics& metrics, Shutdown& shutdown,
                     std::function<void(const std::string&)> log) {
    metrics.add_pacers(options.threads);
    for (size_t i = 0; i < options.threads; ++i)
        pacers_.push_back(std::make_unique<Pacer>(i, options, metrics, shutdown, log, hand_back_));
}

PacerPool::~PacerPool() { stop(); }

// Round robin: streams are alike, and a pacer's load follows its count.
Pacer& PacerPool::next_pacer() { return *pacers_[next_.fetch_add(1, std::memory_order_relaxed) % pacers_.size()]; }

void PacerPool::adopt(int fd, std::shared_ptr<const StreamPlan> plan, ConnectionContext conn) {
    next_pacer().adopt(fd, std::move(plan), std::move(conn));
}

void PacerPool::adopt_body(int fd, DetachedBody body, ConnectionContext conn) {
    next_pacer().adopt_body(fd, std::move(body), std::move(conn));
}

void PacerPool::set_hand_back(std::function<void(int, size_t)> hand_back) { hand_back_ = std::move(hand_back); }

void PacerPool::stop() {
    for (auto& p : pacers_) p->stop();
}

}   // namespace motex::server
