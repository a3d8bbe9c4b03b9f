// Pacer threads: a fixed set of event loops (--pacers, default one per core) that drive every
// live stream once its response head and HELLO are out, so a live stream holds no HTTP worker
// thread (ARCHITECTURE.md, "The path of a live frame").
//
// The connection loop (server/http_server.cpp) hands a detached stream's socket, its plan and
// its connection context to adopt(); from then on its pacer owns all three. Each pacer runs one
// epoll loop over non-blocking sockets and a min-heap of deadlines: a stream's frame is written
// when due (server/pacer_stream.h), a slow reader's unsent bytes are kept up to the send budget
// and then the stream ends, a client that hangs up is noticed by EPOLLRDHUP at once. Shutdown
// (Shutdown::stopping) ends every stream with END "shutdown" and its cursor; stop() joins the
// threads after closing whatever is left.
//
// The same loops write frames?n=N bodies (server/pacer_body.h): adopt_body() takes a connection
// whose response head is out, and a finished keep-alive connection goes back to the HTTP server
// through the hand-back callback.
#pragma once
#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/body_source.h"
#include "server/connection_context.h"
#include "server/streaming.h"

namespace motex::server {

struct Metrics;
class Pacer;
class WriterGate;

struct PacerOptions {
    size_t threads = 1;
    size_t send_budget = size_t(1) << 20;   // bytes a reader has not taken (kernel + motexd) before its stream ends
    double drain_seconds = 10;              // an ending stream's END gets this long to go out (--write-timeout)
    WriterGate* writers = nullptr;          // bounds frames bodies being written (null: no bound)
};

class PacerPool {
public:
    PacerPool(const PacerOptions& options, Metrics& metrics, Shutdown& shutdown,
              std::function<void(const std::string&)> log);
    ~PacerPool();   // stop()
    PacerPool(const PacerPool&) = delete;
    PacerPool& operator=(const PacerPool&) = delete;

    // Takes `fd` (a connected socket whose response head and HELLO were written; closed on
    // every path) with its stream and its connection's context. Thread-safe.
    void adopt(int fd, std::shared_ptr<const StreamPlan> plan, ConnectionContext conn);
    // Takes `fd` (a connected socket whose response head was written) to write `body` on it.
    // Thread-safe.
    void adopt_body(int fd, DetachedBody body, ConnectionContext conn);
    // Where a keep-alive connection goes once its body is out: (socket, requests served). Set
    // before serving. Without it such connections are closed.
    void set_hand_back(std::function<void(int, size_t)> hand_back);
    // Closes every stream still open (their slots and claims released) and joins the threads.
    void stop();
    size_t size() const { return pacers_.size(); }

private:
    Pacer& next_pacer();
    std::function<void(int, size_t)> hand_back_;   // before pacers_: they keep a reference
    std::vector<std::unique_ptr<Pacer>> pacers_;
    std::atomic<size_t> next_{0};
};

}   // namespace motex::server
