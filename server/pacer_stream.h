// One live stream driven by a pacer thread (server/pacer.h): its socket, its plan (player,
// cursor, stop reason, and what it holds: the stream slot, a session claim), its schedule, and
// the bytes the kernel has not taken yet.
//
// A due frame is framed as one HTTP chunk (size line, FRAME message, a CURSOR every
// cursor_every frames, CRLF) in the pacer's scratch buffer and sent at once without blocking;
// only what the kernel does not take is copied into the stream's own `pending_` buffer, so an
// idle stream that keeps up holds no frame bytes. The send budget bounds the bytes a reader has
// not taken: those in the socket's send queue (SIOCOUTQ, sampled once a second, and at every
// frame while the kernel takes nothing more) plus `pending_`. Past it the stream ends: CURSOR + END "limit" (its cursor is the frame after the last one queued, so the
// client resumes exactly) and the last chunk are queued behind them, and the socket is closed
// once they are out or after the drain time, whichever comes first.
//
// A multiplexed stream (StreamPlan::lanes, STREAM.md) is the same with one lane per instance:
// each due tick frames every open lane's next frame into the one chunk (one send for K
// instances), each lane keeps its own writer (delta state), cursor cadence and END, and the
// stream closes after the last lane's END. A single stream is one lane, instance 0.
#pragma once
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include "server/connection_context.h"
#include "server/streaming.h"

namespace motex::server {

struct Metrics;
class Histogram;

class PacedStream {
public:
    using clock = std::chrono::steady_clock;

    // Takes `fd` (closed by the destructor) and the connection's context (its request log line is
    // written by the destructor). The first frame is due at `now`.
    PacedStream(int fd, std::shared_ptr<const StreamPlan> plan, ConnectionContext conn, Metrics& metrics,
                Histogram& pacer_lateness, size_t send_budget, clock::time_point now);
    ~PacedStream();
    PacedStream(const PacedStream&) = delete;
    PacedStream& operator=(const PacedStream&) = delete;

    int fd() const { return fd_; }
    bool done() const { return done_; }
    bool wants_write() const { return pending_off_ < pending_.size(); }   // wait for EPOLLOUT
    // A tick of a multiplexed stream can be larger than --stream-send-budget (1,024 draco frames:
    // 2.7 MB; a delta stream's first tick is all keys): such a stream may fall 4 of its largest
    // ticks behind (for K single streams it would be K budgets).
    size_t send_budget() const { return std::max(send_budget_, 4 * largest_tick_); }
    clock::time_point due() const { return ending_ ? close_by_ : deadline_; }

    // The deadline came: writes the next frame (or ends the stream: shutdown, texture removed,
    // session closed, over budget). `scratch` is the pacer's buffer, reused by every stream.
    void on_due(clock::time_point now, bool stopping, std::vector<uint8_t>& scratch, clock::duration drain);
    // The socket is writable again: sends what is pending.
    void on_writable();
    // Readable, hung up or failed: a client sends nothing on a live stream, so EOF or an error is
    // a disconnect (anything it does send is read and dropped).
    void on_readable();
    // Closes the socket without another byte (the peer is gone, or the player failed).
    void abort() { done_ = true; }
    // Ends the stream now with END `reason` (shutdown), queued behind what is pending.
    void end(const char* reason, clock::time_point now, clock::duration drain);

private:
    struct Lane {
        Lane(std::shared_ptr<const StreamPlan> p, Metrics& metrics) : plan(std::move(p)), writer(metrics) {}
        std::shared_ptr<const StreamPlan> plan;
        StreamWriter writer;
        bool cursor_just_sent = false;
        bool ended = false;
    };
    // Appends CURSOR + END `reason` of one lane to `scratch` (inside an open chunk).
    void end_lane(Lane& lane, const char* reason, std::vector<uint8_t>& scratch);
    // Appends one frame of every open lane (and its CURSOR when due) to `scratch`.
    void frame_tick(std::vector<uint8_t>& scratch);
    // Sends `data` behind what is pending; keeps what the kernel does not take. False: socket gone.
    bool send_or_queue(const uint8_t* data, size_t size);
    bool flush_pending();
    // Queues CURSOR + END `reason` and the last chunk; the socket closes once they are out, or at
    // now + drain.
    void queue_end(const char* reason, std::vector<uint8_t>& scratch, clock::time_point now, clock::duration drain);
    // Sends scratch[start..] (a finished chunk) and the last chunk; the socket closes once they are
    // out, or at now + drain.
    void send_last(std::vector<uint8_t>& scratch, size_t start, clock::time_point now, clock::duration drain);
    void close_now() { done_ = true; }

    int fd_;
    std::shared_ptr<const StreamPlan> plan_;
    ConnectionContext conn_;
    Metrics& metrics_;
    Histogram& pacer_lateness_;
    size_t send_budget_;
    std::vector<std::unique_ptr<Lane>> lanes_;   // one, or one per instance
    size_t open_lanes_ = 0;
    std::vector<uint8_t> pending_;   // bytes the kernel has not taken yet (empty while the reader keeps up)
    size_t pending_off_ = 0;

    clock::duration period_;
    clock::duration max_lag_;
    clock::time_point deadline_;
    clock::time_point close_by_{};   // ending: close at this time even if the END is not out
    uint64_t sent_ = 0;
    size_t kernel_queued_ = 0;   // the socket's send queue (SIOCOUTQ), sampled about once a second
    uint64_t sampled_at_ = 0;    // sent_ when kernel_queued_ was sampled
    size_t largest_tick_ = 0;    // bytes of the largest tick so far (multiplexed streams: the budget's floor)
    uint32_t cursor_every_;
    uint32_t batch_;        // frames per chunk (StreamPlan::batch)
    bool ending_ = false;   // END queued: close once drained
    bool done_ = false;     // close and forget
};

}   // namespace motex::server
