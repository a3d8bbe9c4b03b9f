#include "server/streaming.h"

#include "server/connection_context.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <httplib.h>

#include "proto/weights.h"
#include "server/metrics.h"

namespace motex::server {

void Shutdown::trigger() { stopping_ = true; }

// Plain per-thread sleeps, not one condition variable shared by every stream: a thousand
// streams timing out on one condvar serialize on it (p99 lateness 100+ ms at 250 pdance streams).
// Shutdown is noticed within kShutdownPoll.
bool Shutdown::sleep_until(std::chrono::steady_clock::time_point t) {
    constexpr auto kShutdownPoll = std::chrono::milliseconds(100);
    while (!stopping_.load(std::memory_order_relaxed)) {
        const auto now = std::chrono::steady_clock::now();
        if (now >= t) break;
        std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(t - now, kShutdownPoll));
    }
    return stopping_;
}

uint64_t& thread_stream_bytes() { return ConnectionContext::current().stream_bytes; }

proto::FrameHeader frame_header(const PlayedFrame& f) {
    proto::FrameHeader h;
    h.index = f.index;
    h.source_frame = f.source_frame;
    const bool synthesized = f.source_frame == kNoFrame;
    if (synthesized) h.flags |= proto::kFlagSynthesized;
    if (f.transition_start) h.flags |= proto::kFlagTransitionStart;
    if (f.on_demand) h.flags |= proto::kFlagOnDemand;
    // Inside a transition: its synthesized frames, a cut's landing, and a landing the player
    // marks with step == steps.
    const bool in_transition = synthesized || f.transition_start || f.step > 0;
    if (in_transition) {
        h.transition_from = f.transition.from;
        h.transition_landing = f.transition.landing;
        h.steps = f.transition.steps;
        h.step = synthesized ? f.step : (f.step > 0 ? f.step : f.transition.steps);
    }
    return h;
}

StreamWriter::StreamWriter(httplib::DataSink& sink, Metrics& metrics) : sink_(&sink), metrics_(&metrics) {
    own_.reserve(size_t(1) << 16);
}

StreamWriter::~StreamWriter() { count_frames(); }

void StreamWriter::count_frames() {
    if (uncounted_ > 0 && metrics_) metrics_->frames_sent.fetch_add(uncounted_, std::memory_order_relaxed);
    uncounted_ = 0;
}

void StreamWriter::preamble_and_hello(const std::string& hello_json) {
    proto::append_preamble(*buf_);
    proto::append_hello(*buf_, hello_json);
}

void StreamWriter::frame(const PlayedFrame& f) {
    std::span<const uint8_t> payload = f.encoded;
    proto::FrameHeader h = frame_header(f);
    uint8_t weights[proto::kMaxWeightsPayload];
    if (encoding_ == proto::FrameEncoding::Weights) {
        // The player fills terms for every frame it returns, within its texture (player.cpp).
        for (const FrameTerm& t : f.terms)
            if (t.frame >= frame_count_) throw std::logic_error("a frame term past the texture");
        payload = {weights, proto::write_weights_payload(weights, f.terms)};
        h.flags |= proto::kFlagWeights;
    } else if (encoding_ == proto::FrameEncoding::Delta) {
        // A stream's first frame is a key even when the player has a delta for it: the player
        // may have played frames this client never received (a session streamed before).
        const bool key = !sent_frame_ || f.grid_delta.empty();
        payload = key ? f.grid_key : f.grid_delta;
        h.flags |= key ? proto::kFlagGridKey : proto::kFlagGridDelta;
        sent_frame_ = true;
    }
    if (measuring()) {
        measured_ += proto::kFramePrefixSize + payload.size();
        return;
    }
    // insert, not resize + memcpy: resize zero-fills the bytes it adds (7% of motexd's CPU at
    // 1,000 frames connections). Capacity grows only while smaller than the largest batch.
    uint8_t prefix[proto::kFramePrefixSize];
    proto::write_frame_prefix(prefix, h, payload.size());
    if (instance_) proto::set_instance(prefix, prefix + proto::kHeaderSize, instance_);
    buf_->insert(buf_->end(), prefix, prefix + sizeof prefix);
    if (refs_ && payload.size() >= min_ref_)
        refs_->push_back({buf_->size(), payload});
    else
        buf_->insert(buf_->end(), payload.begin(), payload.end());
    if (++uncounted_ == kCountEvery) count_frames();
}

void StreamWriter::stamp(size_t from) {
    if (instance_) proto::set_instance(buf_->data() + from, buf_->data() + buf_->size(), instance_);
}

void StreamWriter::cursor(const Cursor& c) {
    const size_t from = buf_->size();
    proto::append_cursor(*buf_, c.index, encode_cursor(c));
    stamp(from);
}

void StreamWriter::end(const char* reason, const Cursor& c, bool send_cursor) {
    const size_t from = buf_->size();
    std::string text = encode_cursor(c);
    if (send_cursor) proto::append_cursor(*buf_, c.index, text);
    proto::append_end(*buf_, proto::end_json(reason, text, c.index));
    stamp(from);
    count_frames();
}

void StreamWriter::error(const std::string& code, const std::string& message) {
    proto::append_error(*buf_, proto::error_json(code, message));
}

void StreamWriter::lateness(double seconds) {
    if (metrics_) metrics_->frame_lateness.observe(seconds);
}

bool StreamWriter::flush() {
    if (!ok_) return false;
    if (buf_->empty() || buffering_) return true;
    if (!sink_) {
        measured_ += buf_->size();
        buf_->clear();
        return true;
    }
    ok_ = sink_->write(reinterpret_cast<const char*>(buf_->data()), buf_->size());
    count_frames();
    if (ok_) {
        metrics_->sent_bytes += buf_->size();
        thread_stream_bytes() += buf_->size();
    }
    buf_->clear();   // keeps capacity
    return ok_;
}

namespace {

// The stream loop, shared by writing and measuring. Returns false if a write failed.
bool play_stream(StreamWriter& w, const StreamPlan& plan, Shutdown& shutdown) {
    using clock = std::chrono::steady_clock;
    w.set_encoding(plan.encoding, plan.frame_count);
    w.preamble_and_hello(plan.hello_json);
    if (!w.flush()) return false;

    const bool paced = plan.fps > 0;
    const auto period = paced
        ? std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / plan.fps))
        : clock::duration::zero();
    // A stream that fell behind (a stalled core, a slow reader) catches up by sending the frames
    // it owes back to back, so a client's timeline recovers; past a second behind, it restarts
    // its schedule instead, so a burst never exceeds a second of frames.
    const auto max_lag = std::max<clock::duration>(period * 2, std::chrono::seconds(1));
    const uint32_t cursor_every = std::max<uint32_t>(1, plan.cursor_every);
    const uint32_t batch = paced ? std::max<uint32_t>(1, plan.batch) : 1;
    constexpr size_t kBatchBytes = size_t(1) << 18;   // unpaced: write ~256 KiB at a time (fewer syscalls)

    auto deadline = clock::now();
    uint64_t sent = 0;
    bool cursor_just_sent = false;
    clock::duration rescheduled{0};   // how late this batch was when the schedule restarted
    for (;;) {
        const char* reason = nullptr;
        if (shutdown.stopping())
            reason = proto::kEndShutdown;
        else if (plan.stop_reason)
            reason = plan.stop_reason();
        if (!reason && plan.count && sent >= plan.count) reason = proto::kEndComplete;
        if (reason) {
            w.end(reason, plan.cursor(), !cursor_just_sent);
            return w.flush();
        }
        // A batch's frames (StreamPlan::batch) go together, when the first is due.
        if (paced && sent % batch == 0) {
            rescheduled = clock::duration{0};
            auto now = clock::now();
            if (now < deadline) {
                if (shutdown.sleep_until(deadline)) continue;   // ends with "shutdown"
            } else if (now - deadline > max_lag) {
                rescheduled = now - deadline;
                deadline = now;
            }
        }
        const PlayedFrame& f = plan.next();
        w.frame(f);
        ++sent;
        cursor_just_sent = false;
        if (sent % cursor_every == 0) {
            w.cursor(plan.cursor());
            cursor_just_sent = true;
        }
        if ((paced && sent % batch == 0) || w.buffered() >= kBatchBytes || (plan.count && sent >= plan.count)) {
            if (!w.flush()) return false;
            // Measured once the frames are written, so a slow reader's socket shows as lateness.
            if (paced) {
                const auto first_due = deadline - period * (batch - 1);
                const double late = std::chrono::duration<double>(clock::now() - first_due + rescheduled).count();
                for (uint32_t b = 0; b < batch; ++b)
                    w.lateness(batched_lateness(late, std::chrono::duration<double>(period).count(), b));
            }
        }
        if (paced) deadline += period;
    }
}

}   // namespace

bool run_stream(httplib::DataSink& sink, const StreamPlan& plan, Metrics& metrics, Shutdown& shutdown) {
    StreamWriter w(sink, metrics);
    if (!play_stream(w, plan, shutdown)) return false;
    if (sink.done) sink.done();   // Content-Length responses have no done()
    return true;
}

bool run_live(httplib::DataSink& sink, std::shared_ptr<const StreamPlan> plan, Metrics& metrics, Shutdown& shutdown) {
    ConnectionContext& conn = ConnectionContext::current();
    if (plan->multiplexed() && !conn.can_detach) {   // the router refuses these without pacers
        StreamWriter w(sink, metrics);
        w.preamble_and_hello(plan->hello_json);
        w.error("not_implemented", "multiplexed streams need pacers (--pacers > 0)");
        return w.flush();
    }
    if (!plan->live() || !conn.can_detach) return run_stream(sink, *plan, metrics, shutdown);
    StreamWriter w(sink, metrics);
    w.preamble_and_hello(plan->hello_json);
    if (!w.flush()) return false;
    // false stops httplib's chunked writer before its last chunk; the connection loop sees the
    // plan and hands the socket to a pacer (server/http_server.cpp), which writes the rest.
    conn.detached = std::move(plan);
    return false;
}

uint64_t measure_stream(const StreamPlan& plan) {
    StreamWriter w;
    Shutdown never;
    play_stream(w, plan, never);
    return w.measured();
}

}   // namespace motex::server
