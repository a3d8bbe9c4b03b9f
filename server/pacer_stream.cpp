#include "server/pacer_stream.h"
#include "server/connection_count.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <linux/sockios.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server/metrics.h"
#include "server/send_nonblocking.h"

namespace motex::server {

namespace {

// Room kept in front of a chunk's data for its size line (8 hex digits + CRLF).
constexpr size_t kChunkHead = 10;

// Starts a chunk in `buf`: room for the size line, filled in by finish_chunk.
void begin_chunk(std::vector<uint8_t>& buf) {
    buf.clear();
    buf.resize(kChunkHead);
}

// Writes the size line right before the data and CRLF after it; returns where the chunk starts.
size_t finish_chunk(std::vector<uint8_t>& buf) {
    const size_t size = buf.size() - kChunkHead;
    char head[kChunkHead];
    size_t n = 0;
    char digits[16];
    size_t d = 0;
    for (size_t v = size; d == 0 || v > 0; v >>= 4) digits[d++] = "0123456789abcdef"[v & 15];
    while (d > 0) head[n++] = digits[--d];
    head[n++] = '\r';
    head[n++] = '\n';
    const size_t start = kChunkHead - n;
    std::memcpy(buf.data() + start, head, n);
    buf.push_back('\r');
    buf.push_back('\n');
    return start;
}

}   // namespace

PacedStream::PacedStream(int fd, std::shared_ptr<const StreamPlan> plan, ConnectionContext conn, Metrics& metrics,
                         Histogram& pacer_lateness, size_t send_budget, clock::time_point now)
    : fd_(fd),
      plan_(std::move(plan)),
      conn_(std::move(conn)),
      metrics_(metrics),
      pacer_lateness_(pacer_lateness),
      send_budget_(send_budget),
      deadline_(now),
      cursor_every_(std::max<uint32_t>(1, plan_->cursor_every)),
      batch_(std::max<uint32_t>(1, plan_->batch)) {
    const auto add_lane = [&](std::shared_ptr<const StreamPlan> p) {
        auto& lane = lanes_.emplace_back(std::make_unique<Lane>(std::move(p), metrics));
        lane->writer.set_encoding(lane->plan->encoding, lane->plan->frame_count);
        lane->writer.set_instance(uint16_t(lanes_.size() - 1));
    };
    if (plan_->multiplexed())
        for (const auto& lane : plan_->lanes) add_lane(lane);
    else
        add_lane(plan_);
    open_lanes_ = lanes_.size();
    period_ = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / plan_->fps));
    // As on a worker (streaming.cpp): a stream that fell behind catches up by up to a second of
    // frames back to back; further behind, it restarts its schedule.
    max_lag_ = std::max<clock::duration>(period_ * 2 * batch_, std::chrono::seconds(1));
}

PacedStream::~PacedStream() {
    ::shutdown(fd_, SHUT_RDWR);
    close_connection(fd_);
    conn_.log_detached_end();   // now that its stream ended (routes.cpp)
    // plan_ (and what it holds: the stream slot, a session claim) goes last.
}

bool PacedStream::flush_pending() {
    if (pending_off_ < pending_.size()) {
        const SendResult r = send_nonblocking(fd_, pending_.data() + pending_off_, pending_.size() - pending_off_);
        pending_off_ += r.sent;
        if (r.status != SendStatus::Done) return r.status == SendStatus::WouldBlock;
    }
    pending_.clear();
    pending_.shrink_to_fit();   // a reader that caught up holds no buffer
    pending_off_ = 0;
    return true;
}

bool PacedStream::send_or_queue(const uint8_t* data, size_t size) {
    metrics_.sent_bytes += size;
    conn_.stream_bytes += size;
    size_t sent = 0;
    // What is pending first: a stream catching up runs several ticks before the loop sees its
    // EPOLLOUT, and the kernel may have room by now (a large multiplexed tick).
    if (wants_write() && !flush_pending()) return false;
    if (!wants_write()) {
        const SendResult r = send_nonblocking(fd_, data, size);
        if (r.status == SendStatus::Failed) return false;
        sent = r.sent;
    }
    if (sent < size) {
        if (pending_off_ > 0 && pending_off_ >= pending_.size() / 2) {   // drop what went out
            pending_.erase(pending_.begin(), pending_.begin() + std::ptrdiff_t(pending_off_));
            pending_off_ = 0;
        }
        pending_.insert(pending_.end(), data + sent, data + size);
    }
    return true;
}

void PacedStream::end_lane(Lane& lane, const char* reason, std::vector<uint8_t>& scratch) {
    lane.writer.set_buffer(scratch);
    lane.writer.end(reason, lane.plan->cursor(), !lane.cursor_just_sent);
    lane.ended = true;
    --open_lanes_;
}

void PacedStream::queue_end(const char* reason, std::vector<uint8_t>& scratch, clock::time_point now,
                            clock::duration drain) {
    begin_chunk(scratch);
    for (auto& lane : lanes_)
        if (!lane->ended) end_lane(*lane, reason, scratch);
    send_last(scratch, finish_chunk(scratch), now, drain);
}

void PacedStream::send_last(std::vector<uint8_t>& scratch, size_t start, clock::time_point now, clock::duration drain) {
    static const char kLast[] = "0\r\n\r\n";
    scratch.insert(scratch.end(), kLast, kLast + 5);
    if (!send_or_queue(scratch.data() + start, scratch.size() - start)) return close_now();
    ending_ = true;
    close_by_ = now + drain;
    if (!wants_write()) close_now();
}

void PacedStream::end(const char* reason, clock::time_point now, clock::duration drain) {
    if (ending_ || done_) return;
    std::vector<uint8_t> buf;
    queue_end(reason, buf, now, drain);
}

void PacedStream::frame_tick(std::vector<uint8_t>& scratch) {
    ++sent_;
    const bool cursors = sent_ % cursor_every_ == 0;
    for (auto& lane : lanes_) {
        if (lane->ended) continue;
        // A lane of a multiplexed stream may end alone (its session closed) while the others
        // play on; a single stream's own reason was asked before the tick.
        const char* own = nullptr;
        if (lane->plan != plan_ && lane->plan->stop_reason) own = lane->plan->stop_reason();
        if (own) {
            end_lane(*lane, own, scratch);
            continue;
        }
        lane->writer.set_buffer(scratch);
        lane->writer.frame(lane->plan->next());
        lane->cursor_just_sent = cursors;
        if (cursors) lane->writer.cursor(lane->plan->cursor());
    }
}

void PacedStream::on_due(clock::time_point now, bool stopping, std::vector<uint8_t>& scratch, clock::duration drain) {
    if (done_) return;
    if (ending_) return close_now();   // the drain time passed with the END still unsent
    const char* reason = stopping ? proto::kEndShutdown : plan_->stop_reason ? plan_->stop_reason() : nullptr;
    if (reason) {
        return queue_end(reason, scratch, now, drain);
    }
    clock::duration rescheduled{0};   // how late this frame was when the schedule restarted
    const clock::duration lag = now - deadline_;
    // Catching up sends the ticks due back to back; never more of them than half the send budget,
    // or motexd's own stall (a loaded host, a paused process) would end readers that kept up:
    // 18 ticks of a 256-instance draco stream are 12 MB. Past that the schedule restarts.
    const double ticks_due = std::chrono::duration<double>(lag) / std::chrono::duration<double>(period_ * batch_);
    if (lag > max_lag_ || ticks_due * double(largest_tick_) > double(send_budget()) / 2) {
        rescheduled = lag;
        deadline_ = now;
    }
    begin_chunk(scratch);
    // A batch (StreamPlan::batch) is its frames in one chunk, sent when the first is due.
    for (uint32_t b = 0; b < batch_ && open_lanes_ > 0; ++b) frame_tick(scratch);
    const size_t start = finish_chunk(scratch);
    if (open_lanes_ == 0) return send_last(scratch, start, now, drain);   // every lane has ended
    if (!send_or_queue(scratch.data() + start, scratch.size() - start)) return close_now();
    // Measured once the kernel took the frames or they were queued behind a slow reader's bytes;
    // a batch's later frames went early (0 unless the first was more than their lead late).
    const double late = std::chrono::duration<double>(clock::now() - deadline_ + rescheduled).count();
    const double period = std::chrono::duration<double>(period_).count();
    for (uint32_t b = 0; b < batch_; ++b) {
        const double l = batched_lateness(late, period, b);
        metrics_.frame_lateness.observe(l);
        pacer_lateness_.observe(l);
    }
    deadline_ += period_ * batch_;
    // A syscall, so not at every frame of a reader that keeps up.
    if (wants_write() || sent_ - sampled_at_ >= cursor_every_) {
        sampled_at_ = sent_;
        int queued = 0;
        kernel_queued_ = ::ioctl(fd_, SIOCOUTQ, &queued) == 0 && queued > 0 ? size_t(queued) : 0;
    }
    largest_tick_ = std::max(largest_tick_, scratch.size() - start);
    if (kernel_queued_ + (pending_.size() - pending_off_) > send_budget()) {
        // The reader fell behind by more than the budget: END "limit" with its cursor, behind
        // what it has not read (it may never read it: then the socket closes after `drain`).
        ++metrics_.streams_over_budget;
        queue_end(proto::kEndLimit, scratch, now, drain);
    }
}

void PacedStream::on_writable() {
    if (done_) return;
    if (!flush_pending()) return close_now();
    if (ending_ && !wants_write()) close_now();
}

void PacedStream::on_readable() {
    char buf[4096];
    for (int i = 0; i < 16; ++i) {   // bounded: a client streaming bytes at us cannot hold the loop
        ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
        if (n > 0) continue;
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
        return close_now();   // EOF or error: the client went away
    }
}

}   // namespace motex::server
