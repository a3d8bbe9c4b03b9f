#include "server/pacer_body.h"
#include "server/connection_count.h"

#include <algorithm>
#include <sys/socket.h>
#include <unistd.h>

#include "server/metrics.h"
#include "server/writer_gate.h"

namespace motex::server {

PacedBody::PacedBody(int fd, DetachedBody job, ConnectionContext conn, Metrics& metrics, WriterGate* gate,
                     std::function<void()> granted, clock::duration write_timeout, clock::time_point now)
    : fd_(fd),
      job_(std::move(job)),
      conn_(std::move(conn)),
      metrics_(metrics),
      gate_(gate && !gate->unlimited() ? gate : nullptr),
      granted_(std::move(granted)),
      write_timeout_(write_timeout),
      grace_(std::chrono::milliseconds(gate_ ? gate_->grace_ms() : 0)),
      progress_at_(now) {
    if (job_.holding) {   // the worker sent what the socket took at once: wait for it to drain
        holding_ = true;
        blocked_ = true;
        blocked_since_ = now;
        return;
    }
    start(now);
}

PacedBody::~PacedBody() {
    release_slot();
    if (fd_ >= 0) {
        ::shutdown(fd_, SHUT_RDWR);
        close_connection(fd_);
    }
    conn_.log_detached_end();   // now that its body ended (routes.cpp)
}

void PacedBody::release_slot() {
    if (holding_ && gate_) gate_->release();
    holding_ = false;
}

PacedBody::clock::time_point PacedBody::due() const {
    if (done()) return clock::time_point::max();
    clock::time_point t = stop_by_;
    if (turn_) t = std::min(t, turn_at_);
    if (blocked_) {
        t = std::min(t, progress_at_ + write_timeout_);
        if (holding_ && gate_) t = std::min(t, blocked_since_ + grace_);
    }
    return t;
}

void PacedBody::start(clock::time_point now) {
    if (holding_ || waiting_) return;
    if (!gate_ || gate_->acquire_async(granted_)) {
        holding_ = true;
        pump(now);
    } else {
        waiting_ = true;
    }
}

void PacedBody::on_granted(clock::time_point now) {
    waiting_ = false;
    holding_ = true;
    if (done()) return release_slot();
    blocked_ = false;   // try the socket again: it may have drained while the body queued
    pump(now);
}

void PacedBody::on_writable(clock::time_point now) {
    if (done()) return;
    blocked_ = false;
    progress_at_ = now;
    if (holding_) return pump(now);
    start(now);   // gave its slot up while the socket was full: queue again
}

void PacedBody::on_due(clock::time_point now) {
    if (done()) return;
    if (now >= stop_by_) return abort();
    if (blocked_ && now - progress_at_ >= write_timeout_) return abort();   // the reader stalled
    if (blocked_ && holding_ && gate_ && now - blocked_since_ >= grace_) {
        release_slot();   // a slow reader: the next body goes while this socket drains
        return;
    }
    if (turn_ && now >= turn_at_ && holding_) {
        turn_ = false;
        pump(now);
    }
}

void PacedBody::stop_by(clock::time_point t) {
    job_.keep_alive = false;
    stop_by_ = std::min(stop_by_, t);
}

void PacedBody::pump(clock::time_point now) {
    turn_ = false;
    const uint64_t before = job_.sent;
    const BodySend r = job_.send_some(fd_, metrics_, conn_.stream_bytes, kPiecesPerTurn);
    if (job_.sent > before) progress_at_ = now;
    switch (r) {
        case BodySend::Done: return finish();
        case BodySend::Failed: return abort();
        case BodySend::WouldBlock:
            blocked_ = true;
            blocked_since_ = now;
            return;
        case BodySend::Yield:   // let the other sockets have the loop
            turn_ = true;
            turn_at_ = now;
            return;
    }
}

void PacedBody::finish() {
    release_slot();
    // A body shorter or longer than its Content-Length would desynchronize the next response.
    if (job_.keep_alive && job_.sent == job_.length)
        given_back_ = true;
    else
        done_ = true;
}

int PacedBody::take_fd() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
}

}   // namespace motex::server
