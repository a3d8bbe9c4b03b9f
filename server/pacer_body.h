// A frames?n=N response body written by a pacer thread (server/pacer.h) as its socket drains,
// so a body in progress holds no HTTP worker thread.
//
// The worker answers the request up to the response head (length, cursor headers) and hands
// the connection over with a DetachedBody (server/body_source.h). The pacer then sends the body
// in pieces (up to kSendPiece bytes, one sendmsg each), without blocking: a piece the kernel
// does not take waits in the source's buffer for EPOLLOUT, and at most kPiecesPerTurn pieces go
// per loop turn, so one fast reader cannot hold the loop. When the last byte is out, a keep-alive connection goes
// back to the HTTP server for its next request; otherwise it is closed.
//
// The writer gate (server/writer_gate.h) bounds these bodies as it bounds workers': a body takes
// a slot before its first byte (acquire_async, in arrival order with the workers), a body whose
// socket stays full for the gate's grace period gives its slot up and queues again once the
// socket drains, and a reader that takes nothing for the write timeout is dropped.
#pragma once
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>

#include "server/body_source.h"
#include "server/connection_context.h"

namespace motex::server {

struct Metrics;
class WriterGate;

class PacedBody {
public:
    using clock = std::chrono::steady_clock;
    // Pieces per loop turn: up to 4 MiB, but a socket with its unsent queue bounded (from 32
    // connections, TCP_NOTSENT_LOWAT) takes about 128 KiB a call and then says EAGAIN.
    static constexpr int kPiecesPerTurn = 4;

    // Takes `fd` (closed by the destructor unless taken back by take_fd()). `gate` may be null
    // (no limit); `granted` is what the gate calls when it hands this body a slot later.
    PacedBody(int fd, DetachedBody job, ConnectionContext conn, Metrics& metrics, WriterGate* gate,
              std::function<void()> granted, clock::duration write_timeout, clock::time_point now);
    ~PacedBody();
    PacedBody(const PacedBody&) = delete;
    PacedBody& operator=(const PacedBody&) = delete;

    int fd() const { return fd_; }
    bool done() const { return done_ || given_back_; }
    bool given_back() const { return given_back_; }   // finished; the connection goes on (take_fd)
    bool wants_write() const { return blocked_ && (holding_ || !waiting_); }   // wait for EPOLLOUT
    // Next time on_due() has something to do (a turn to write, the grace, the write timeout).
    clock::time_point due() const;
    size_t served() const { return job_.served; }

    // The gate handed over the slot asked for.
    void on_granted(clock::time_point now);
    void on_writable(clock::time_point now);
    void on_due(clock::time_point now);
    // The client shut its side: finish the body (it may still read), but no keep-alive after.
    void on_peer_closed() { job_.keep_alive = false; }
    void abort() { done_ = true; }
    // Shutdown: no keep-alive, and closed at `t` if not finished.
    void stop_by(clock::time_point t);
    // A finished keep-alive body's socket, for the HTTP server (it is no longer this body's).
    int take_fd();

private:
    void start(clock::time_point now);   // ask for a slot, or write if one is held
    void pump(clock::time_point now);
    void finish();
    void release_slot();

    int fd_;
    DetachedBody job_;
    ConnectionContext conn_;
    Metrics& metrics_;
    WriterGate* gate_;
    std::function<void()> granted_;
    clock::duration write_timeout_;
    clock::duration grace_;
    bool holding_ = false;   // a gate slot (or no gate)
    bool waiting_ = false;   // a slot asked for, not granted yet
    bool blocked_ = false;   // the socket took nothing more: wait for EPOLLOUT
    bool turn_ = false;      // more to write: go again next turn
    bool done_ = false;
    bool given_back_ = false;
    clock::time_point turn_at_{};
    clock::time_point blocked_since_{};
    clock::time_point progress_at_{};
    clock::time_point stop_by_ = clock::time_point::max();
};

}   // namespace motex::server
