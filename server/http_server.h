// motexd's httplib::Server: exposes the listening socket (to raise the backlog) and runs each
// connection's keep-alive loop itself.
//
// cpp-httplib 0.11.4 waits for a keep-alive connection's next request in a loop of poll(10 ms) +
// sleep(1 ms) on the connection's thread (httplib::detail::keep_alive): ~90 wake-ups a second per
// idle connection. With 1,000 keep-alive connections, each idle while its last response drains
// from the socket buffer, that is ~90,000 useless wake-ups a second that starved the client and
// the writers (frames responses at 0.1x nginx). Here a connection's thread sleeps in one poll()
// until its next request arrives (httplib's process_request, which is protected, then parses and
// answers it exactly as before), and writes go through server/socket_stream.h.
//
// The loop also reads each request head itself, bounded in bytes and time, and checks it
// (server/request_head.h) before httplib sees it. Every connection holds a pool thread while it
// is idle or sending its head; when more than --max-waiting-connections do so at once (a
// slowloris, or idle keep-alive clients filling the pool), each of them that has waited over
// a second is closed, so requests that arrive whole still get threads.
//
// With idle parking on, a connection with nothing to read (a fresh one whose request has not
// arrived, or a keep-alive one between requests) leaves its worker for server/idle_parker.h,
// which hands it back when bytes arrive: idle connections hold no thread, so the pool can be
// small and a slowloris of idle connections cannot starve requests.
//
// A live stream's body stops after its HELLO when the connection has pacers
// (ConnectionContext::detached, server/streaming.h run_live); the loop then gives the socket to a
// pacer (server/pacer.h) instead of closing it, and the worker thread goes back to the pool.
#pragma once
#include <atomic>
#include <cstdint>
#include <functional>
#include <httplib.h>
#include <memory>
#include <string>
#include <string_view>

#include "server/request_head.h"

namespace motex::server {

// The one file that touches httplib::Server internals: the protected members svr_sock_,
// read_timeout_sec_/usec_, write_timeout_sec_/usec_, keep_alive_max_count_, and the virtual
// process_and_close_socket / protected process_request of cpp-httplib 0.11.4. Another version
// may rename or change them (and its keep-alive loop may no longer need replacing): check
// http_server.cpp against it before changing this pin.
static_assert(std::string_view(CPPHTTPLIB_VERSION) == "0.11.4",
              "server/http_server.cpp overrides cpp-httplib 0.11.4 internals; re-check them for this version");

class SocketStream;
class PacerPool;
class IdleParker;
class WorkerQueue;
struct WorkerCounters;

struct ConnectionLimits {
    HeadLimits head;
    double header_timeout = 10;    // seconds from a head's first byte to its end
    size_t max_waiting = 0;        // connections idle or sending a head before pressure (0: none)
    double pressure_timeout = 1;   // seconds a waiting connection keeps its thread under pressure
};

class HttpServer : public httplib::Server {
public:
    HttpServer();
    ~HttpServer() override;
    // Serves connections on `threads` workers (server/worker_pool.h; `counters`, may be null,
    // counts their wake-ups); with `park_idle`, idle connections wait in an IdleParker instead of
    // on a worker (`parked_gauge`, may be null, counts them). Call before listening.
    void set_workers(size_t threads, bool park_idle, std::atomic<int64_t>* parked_gauge = nullptr,
                     WorkerCounters* counters = nullptr);
    size_t parked_connections() const;
    int listen_socket() const { return svr_sock_; }
    // Idle keep-alive connections are closed after this long.
    void set_idle_timeout(double seconds);
    // After a response, how long a worker waits for the next request before parking (0: at once).
    void set_keep_alive_wait(int ms) { keep_alive_wait_ms_ = ms; }
    // TCP_NOTSENT_LOWAT, in bytes, for a connection a frames body goes on (0: left alone).
    void set_body_lowat(size_t bytes) { body_lowat_ = bytes; }
    void set_connection_limits(const ConnectionLimits& limits) { limits_ = limits; }
    void set_log(std::function<void(const std::string&)> log) { log_ = std::move(log); }
    size_t waiting_connections() const { return waiting_; }
    // Live streams go to these pacers once their HELLO is out, and frames bodies once their head
    // is (null: both stay on their worker). Sets the pool's hand-back to this server.
    void set_pacers(PacerPool* pacers);
    // New connections beyond `n` open ones (on workers, parked, on pacers) get a 503 and are
    // closed (0: no limit). The count is server/connection_count.h's.
    void set_max_connections(size_t n) { max_connections_ = n; }

private:
    friend class WorkerQueue;
    bool process_and_close_socket(socket_t sock) override;
    // One connection's keep-alive loop, from its `served`-th request (it was parked before).
    // `readable`: the parker saw bytes of that request arrive, so no poll() is needed first.
    bool serve(socket_t sock, size_t served, bool readable);
    void resume(int sock, size_t served, bool readable);
    // A keep-alive connection a pacer finished a body on: parked until its next request.
    void hand_back(int sock, size_t served);
    void reject(SocketStream& strm, int status, const std::string& code, const std::string& message);

    int idle_timeout_ms_ = 5000;
    ConnectionLimits limits_;
    std::function<void(const std::string&)> log_;
    std::atomic<size_t> waiting_{0};
    PacerPool* pacers_ = nullptr;
    size_t max_connections_ = 0;
    std::unique_ptr<IdleParker> parker_;
    int next_request_wait_ms(size_t served) const;
    int keep_alive_wait_ms_ = 0;
    size_t body_lowat_ = 0;
    std::atomic<WorkerQueue*> workers_{nullptr};   // the pool listen() made, while it runs
};

}   // namespace motex::server
