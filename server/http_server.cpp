#include "server/http_server.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <poll.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

#include "server/connection_context.h"
#include "server/connection_count.h"
#include "server/idle_parker.h"
#include "server/pacer.h"
#include "server/params.h"
#include "server/request_id.h"
#include "server/socket_stream.h"
#include "server/worker_pool.h"

namespace motex::server {

namespace {

using steady = std::chrono::steady_clock;

const char* reason(int status) {
    switch (status) {
        case 400: return "Bad Request";
        case 413: return "Payload Too Large";
        case 415: return "Unsupported Media Type";
        case 431: return "Request Header Fields Too Large";
        case 503: return "Service Unavailable";
        default: return "Error";
    }
}

// A JSON error answered before routing, with a fresh request id (current_request_id()), on a
// connection that closes after it. `extra`: more header lines, each ending in CRLF.
std::string early_error(int status, const std::string& code, const std::string& message, const char* extra = "") {
    current_request_id() = new_request_id();
    const std::string body = error_body(code, message);
    return "HTTP/1.1 " + std::to_string(status) + " " + reason(status) +
        "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n" + extra +
        "Connection: close\r\nX-Request-Id: " + current_request_id() + "\r\n\r\n" + body;
}

struct Counted {
    std::atomic<size_t>& n;
    explicit Counted(std::atomic<size_t>& c) : n(c) { ++n; }
    ~Counted() { --n; }
};

// After an error the peer may still be sending: stop writing, then read and drop a bounded
// amount (1 s, 8 MiB) so our answer is not lost to a reset, and close.
void linger_close(int sock) {
    ::shutdown(sock, SHUT_WR);
    char buf[16384];
    size_t dropped = 0;
    const auto deadline = steady::now() + std::chrono::seconds(1);
    while (dropped < (8u << 20) && steady::now() < deadline) {
        if (poll_socket(sock, POLLIN, 100) <= 0) continue;
        ssize_t n = ::recv(sock, buf, sizeof buf, 0);
        if (n <= 0) break;
        dropped += size_t(n);
    }
}

}   // namespace

// The worker pool listen() creates and owns. listen() calls shutdown() once its accept loop has
// ended: the parker stops first, so no parked connection is resumed into a pool that is going.
class WorkerQueue : public httplib::TaskQueue {
public:
    WorkerQueue(HttpServer& server, size_t threads, size_t awake_target, WorkerCounters* counters)
        : server_(server), pool_(threads, awake_target, kStall, counters) {
        server_.workers_ = this;
    }
    void enqueue(std::function<void()> fn) override {
        ++backlog_;
        pool_.enqueue([this, fn = std::move(fn)] {
            --backlog_;
            fn();
        });
    }
    const std::atomic<size_t>& backlog() const { return backlog_; }
    void shutdown() override {
        if (server_.parker_) server_.parker_->stop();
        server_.workers_ = nullptr;
        pool_.shutdown();
    }

private:
    // A connection queued this long while every awake worker is held gets a sleeper woken for it.
    static constexpr auto kStall = std::chrono::milliseconds(2);
    HttpServer& server_;
    std::atomic<size_t> backlog_{0};   // connections queued for a worker
    WorkerPool pool_;
};

HttpServer::HttpServer() = default;
HttpServer::~HttpServer() = default;

void HttpServer::set_workers(size_t threads, bool park_idle, std::atomic<int64_t>* parked_gauge,
                             WorkerCounters* counters) {
    // With pacers a worker serves one request and lets go: one awake worker per core keeps the
    // cores busy without a wake-up per request (server/worker_pool.h). Without them every live
    // stream holds its worker for good, so each connection wakes one, as httplib's pool did.
    const size_t awake = park_idle ? std::max<size_t>(1, std::thread::hardware_concurrency()) : threads;
    new_task_queue = [this, threads, awake, counters] { return new WorkerQueue(*this, threads, awake, counters); };
    if (park_idle)
        parker_ = std::make_unique<IdleParker>([this](int s, size_t served) { resume(s, served, true); }, parked_gauge);
}

// A keep-alive client's next request often follows its last response within microseconds:
// waiting that long on this worker saves the parker's wake-up and a hand-off to a worker (two
// context switches a request), but only after a response and while no connection waits for a
// worker, so idle connections still cost no thread (BENCHMARKS.md "Keep-alive wait").
int HttpServer::next_request_wait_ms(size_t served) const {
    WorkerQueue* q = workers_.load();
    return served > 0 && keep_alive_wait_ms_ > 0 && q && q->backlog() == 0 ? keep_alive_wait_ms_ : 0;
}

size_t HttpServer::parked_connections() const { return parker_ ? parker_->parked() : 0; }

void HttpServer::resume(int sock, size_t served, bool readable) {
    if (WorkerQueue* q = workers_.load())
        q->enqueue([this, sock, served, readable] { serve(sock, served, readable); });
    else
        close_connection(sock);
}

void HttpServer::set_pacers(PacerPool* pacers) {
    pacers_ = pacers;
    if (pacers_) pacers_->set_hand_back([this](int sock, size_t served) { hand_back(sock, served); });
}

void HttpServer::hand_back(int sock, size_t served) {
    if (svr_sock_ == INVALID_SOCKET) {   // stopping
        close_connection(sock);
        return;
    }
    if (parker_) {
        parker_->park(sock, served, steady::now() + std::chrono::milliseconds(idle_timeout_ms_));
        return;
    }
    resume(sock, served, false);
}

void HttpServer::set_idle_timeout(double seconds) {
    idle_timeout_ms_ = int(std::max<long>(1, std::lround(seconds * 1000)));
    set_keep_alive_timeout(std::max<time_t>(1, time_t(std::ceil(seconds))));   // sent in Keep-Alive
}

void HttpServer::reject(SocketStream& strm, int status, const std::string& code, const std::string& message) {
    const std::string out = early_error(status, code, message);
    strm.write(out.data(), out.size());
    if (log_)
        log_("req=" + current_request_id() + " rejected before routing: " + std::to_string(status) + " " + message);
}

bool HttpServer::process_and_close_socket(socket_t sock) {
    // A fresh connection (resumed ones come back through serve()): over --max-connections it gets
    // a 503 at once and is closed, before it costs a read or a parser.
    const int64_t open = open_connections().fetch_add(1, std::memory_order_relaxed) + 1;
    if (max_connections_ > 0 && open > int64_t(max_connections_)) {
        const std::string out = early_error(
            503, "too_many_connections",
            "motexd holds " + std::to_string(max_connections_) + " connections (--max-connections); retry later",
            "Retry-After: 1\r\n");
        [[maybe_unused]] ssize_t n = ::send(sock, out.data(), out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
        refused_connections().fetch_add(1, std::memory_order_relaxed);
        ::shutdown(sock, SHUT_RDWR);
        close_connection(sock);
        return false;
    }
    return serve(sock, 0, false);
}

bool HttpServer::serve(socket_t sock, size_t served, bool readable) {
    using std::chrono::microseconds;
    using std::chrono::seconds;
    ConnectionContext conn;   // this connection's state, for its stream and its handlers
    conn.can_detach = pacers_ != nullptr;
    conn.body_lowat = body_lowat_;
    if (WorkerQueue* q = workers_.load()) conn.pool_backlog = &q->backlog();
    ConnectionScope serving(conn);
    SocketStream strm(sock, seconds(read_timeout_sec_) + microseconds(read_timeout_usec_),
                      seconds(write_timeout_sec_) + microseconds(write_timeout_usec_), &conn);
    conn.stream = &strm;
    const auto pressure = std::chrono::milliseconds(int64_t(limits_.pressure_timeout * 1000));
    auto pressured = [&](steady::time_point since) {
        return limits_.max_waiting > 0 && waiting_ > limits_.max_waiting && steady::now() - since > pressure;
    };
    // Waits for the next request in slices, so a stopping server closes idle connections within
    // a slice instead of after the whole idle timeout.
    constexpr int kSliceMs = 250;
    auto next_request = [&](steady::time_point since) {
        if (strm.ready_to_read()) return true;
        for (int left = idle_timeout_ms_; left > 0 && svr_sock_ != INVALID_SOCKET && !pressured(since);
             left -= kSliceMs) {
            int r = poll_socket(sock, POLLIN, std::min(left, kSliceMs));
            if (r != 0) return r > 0;
        }
        return false;
    };
    bool ok = false, linger = false;
    std::string head;
    const size_t max_requests = std::max<size_t>(1, keep_alive_max_count_);
    for (size_t left = max_requests - std::min(served, max_requests - 1); left > 0 && svr_sock_ != INVALID_SOCKET;
         --left, ++served) {
        if (parker_ && !readable && !strm.has_buffered_input()) {
            const int r = poll_socket(sock, POLLIN, next_request_wait_ms(served));
            if (r == 0) {
                // Nothing to read yet: wait in the parker, not on this thread (it owns the socket now).
                parker_->park(sock, served, steady::now() + std::chrono::milliseconds(idle_timeout_ms_));
                return ok;
            }
            readable = r > 0;
        }
        if (readable) strm.mark_readable();
        readable = false;
        bool got = false, too_large = false;
        {
            Counted waiting(waiting_);
            const auto since = steady::now();
            if (!next_request(since)) break;
            const auto head_deadline =
                steady::now() + std::chrono::milliseconds(int64_t(limits_.header_timeout * 1000));
            got = strm.read_head(head, limits_.head.max_header_bytes, too_large, [&] {
                return svr_sock_ == INVALID_SOCKET || steady::now() > head_deadline || pressured(since);
            });
        }
        if (!got) {
            if (too_large) {
                reject(strm, 431, "header_too_large",
                       "the request head is over " + std::to_string(limits_.head.max_header_bytes) + " bytes");
                linger = true;
            }
            break;
        }
        HeadVerdict v = check_request_head(head, limits_.head);
        if (v.status) {
            reject(strm, v.status, v.code, v.message);
            linger = true;
            break;
        }
        RequestContext& ctx = conn.request;
        ctx = RequestContext{};
        ctx.range = std::move(v.range);
        ctx.body_limit = v.body_limit;
        strm.push_head(std::move(v.head), v.body_cap, &ctx.body_over_limit);
        bool connection_closed = false;
        ok = process_request(strm, left == 1, connection_closed, {});
        if (conn.detached) {
            // A live stream whose HELLO is out: its pacer owns the socket from here (anything the
            // client pipelined behind the request is dropped: a live stream is its last).
            auto plan = std::move(conn.detached);
            conn.stream = nullptr;
            pacers_->adopt(sock, std::move(plan), std::move(conn));
            return true;
        }
        if (conn.detached_body) {
            // A frames body whose head is out: its pacer writes it and, on a keep-alive
            // connection, gives the socket back (set_pacers) for the next request.
            auto body = std::move(conn.detached_body);
            body->keep_alive = !connection_closed && left > 1 && svr_sock_ != INVALID_SOCKET;
            body->served = served + 1;
            conn.stream = nullptr;
            pacers_->adopt_body(sock, std::move(*body), std::move(conn));
            return true;
        }
        if (conn.body_written) {
            conn.body_written = false;
            ok = true;
        }
        if (ctx.body_over_limit) linger = true;
        if (!ok || connection_closed || ctx.body_over_limit) break;
    }
    if (linger) linger_close(sock);
    ::shutdown(sock, SHUT_RDWR);
    close_connection(sock);
    return ok;
}

}   // namespace motex::server
