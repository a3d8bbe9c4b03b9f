#include "server/body_source.h"

#include <algorithm>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include "proto/stream.h"
#include "server/connection_context.h"
#include "server/connection_count.h"
#include "server/metrics.h"
#include "server/send_nonblocking.h"
#include "server/socket_stream.h"
#include "server/writer_gate.h"

namespace motex::server {

namespace {

class PlayedBody final : public BodySource {
public:
    PlayedBody(std::shared_ptr<const StreamPlan> plan, Metrics& metrics,
               std::function<void(std::span<const uint8_t>)> tee)
        : plan_(std::move(plan)),
          writer_(metrics),
          tee_(std::move(tee)),
          cursor_every_(std::max<uint32_t>(1, plan_->cursor_every)) {
        writer_.set_buffer(buf_);
        writer_.set_encoding(plan_->encoding, plan_->frame_count);
    }

    std::span<const iovec> next(size_t max) override {
        buf_.clear();
        if (!started_) {
            writer_.preamble_and_hello(plan_->hello_json);
            started_ = true;
        }
        // As play_stream does for a finite plan: a frames plan has no stop reason, and a body
        // under way is finished whole (its length is in the head already), shutdown or not.
        max = std::min(max, kBodyPiece);   // what this body copies at a time
        while (!ended_ && buf_.size() < max) {
            if (sent_ >= plan_->count) {
                writer_.end(proto::kEndComplete, plan_->cursor(), !cursor_just_sent_);
                ended_ = true;
                break;
            }
            writer_.frame(plan_->next());
            ++sent_;
            cursor_just_sent_ = sent_ % cursor_every_ == 0;
            if (cursor_just_sent_) writer_.cursor(plan_->cursor());
        }
        if (buf_.empty()) return {};
        if (tee_) tee_({buf_.data(), buf_.size()});
        iov_ = {buf_.data(), buf_.size()};
        return {&iov_, 1};
    }

private:
    std::shared_ptr<const StreamPlan> plan_;
    StreamWriter writer_;
    std::function<void(std::span<const uint8_t>)> tee_;
    std::vector<uint8_t> buf_;
    iovec iov_{};
    uint32_t cursor_every_;
    uint64_t sent_ = 0;
    bool started_ = false;
    bool ended_ = false;
    bool cursor_just_sent_ = false;
};

class CachedBody final : public BodySource {
public:
    CachedBody(std::shared_ptr<const CachedResponse> r, Metrics& metrics) : r_(std::move(r)), metrics_(metrics) {}

    std::span<const iovec> next(size_t max) override {
        const size_t n = std::min(max, r_->body.size() - off_);
        iov_ = {const_cast<uint8_t*>(r_->body.data()) + off_, n};
        off_ += n;
        if (off_ == r_->body.size() && !counted_) {
            metrics_.frames_sent += r_->frames;
            counted_ = true;
        }
        if (n == 0) return {};
        return {&iov_, 1};
    }

private:
    std::shared_ptr<const CachedResponse> r_;
    Metrics& metrics_;
    iovec iov_{};
    size_t off_ = 0;
    bool counted_ = false;
};

}   // namespace

std::unique_ptr<BodySource> played_body(std::shared_ptr<const StreamPlan> plan, Metrics& metrics,
                                        std::function<void(std::span<const uint8_t>)> tee) {
    return std::make_unique<PlayedBody>(std::move(plan), metrics, std::move(tee));
}

std::unique_ptr<BodySource> cached_body(std::shared_ptr<const CachedResponse> response, Metrics& metrics) {
    return std::make_unique<CachedBody>(std::move(response), metrics);
}

BodySend DetachedBody::send_some(int fd, Metrics& metrics, uint64_t& stream_bytes, int max_pieces) {
    for (int pieces = 0;;) {
        if (at == piece.size()) {
            if (max_pieces > 0 && pieces == max_pieces) return BodySend::Yield;
            piece = source->next(kSendPiece);
            at = off = 0;
            ++pieces;
            if (piece.empty()) return BodySend::Done;
        }
        iovec v[kSendIovecs];   // a whole piece per sendmsg
        const size_t k = std::min(kSendIovecs, piece.size() - at);
        std::copy_n(piece.begin() + ptrdiff_t(at), k, v);
        v[0].iov_base = static_cast<uint8_t*>(v[0].iov_base) + off;
        v[0].iov_len -= off;
        const SendResult r = send_gather_nonblocking(fd, v, k);
        sent += r.sent;
        metrics.sent_bytes += r.sent;
        stream_bytes += r.sent;
        for (size_t n = r.sent; n > 0;) {   // advance past what went
            const size_t left = piece[at].iov_len - off;
            if (n < left) {
                off += n;
                break;
            }
            n -= left;
            ++at;
            off = 0;
        }
        if (r.status == SendStatus::Failed) return BodySend::Failed;
        if (r.status == SendStatus::WouldBlock) return BodySend::WouldBlock;
    }
}

namespace {

// Left to itself the kernel lets each connection queue megabytes not yet sent (tcp_wmem). With
// many connections reading bodies at once, those bytes wait long enough to leave the CPU caches,
// and both motexd's copy in and the reader's copy out run from memory. From kManyConnections
// open connections on, a body's unsent queue is bounded (TCP_NOTSENT_LOWAT; bytes in flight still
// grow with the path); below, the whole body goes to the kernel at once, which is what a lone
// client's latency wants. Measured: BENCHMARKS.md, "Body send queue".
constexpr int64_t kManyConnections = 32;

void limit_unsent(int sock, size_t bytes, int& set) {
    if (bytes == 0) return;   // --body-lowat-kb 0: never touched
    // 0 puts the kernel's default back (the connection may have had a bound from a busier moment).
    const bool many = open_connections().load(std::memory_order_relaxed) >= kManyConnections;
    const int v = many ? int(std::min<size_t>(bytes, size_t(1) << 30)) : 0;
    if (v == set) return;                                               // a keep-alive loop's next body: already so
    ::setsockopt(sock, IPPROTO_TCP, TCP_NOTSENT_LOWAT, &v, sizeof v);   // best effort: a hint
    set = v;
}

}   // namespace

bool start_whole_body(uint64_t length, const std::function<std::unique_ptr<BodySource>()>& make,
                      std::shared_ptr<void> holds, WriterGate* gate, Metrics& metrics) {
    ConnectionContext& conn = ConnectionContext::current();
    if (!conn.can_detach || !conn.stream || conn.stream->has_buffered_input()) return false;
    limit_unsent(conn.stream->socket(), conn.body_lowat, conn.lowat_set);
    auto body = std::make_shared<DetachedBody>();
    body->source = make();
    body->length = length;
    body->holds = std::move(holds);
    if (gate && gate->unlimited()) gate = nullptr;
    body->holding = !gate || gate->try_acquire();
    if (body->holding) {
        // What the socket takes now goes from here: a body that fits the socket buffers (most,
        // on a fast reader) never leaves this worker.
        const BodySend r = body->send_some(conn.stream->socket(), metrics, conn.stream_bytes);
        if (r != BodySend::WouldBlock) {
            if (gate) gate->release();
            // Done: the keep-alive loop goes on here. Failed: the client is gone, httplib closes.
            conn.body_written = r == BodySend::Done && body->sent == length;
            return true;
        }
    }
    conn.detached_body = std::move(body);
    return true;
}

}   // namespace motex::server
