// Writing motex streams (proto/STREAM.md) to an HTTP response: the frames?n=N body and the
// endless, paced live stream.
//
// Serving a frame costs one memcpy of its pre-encoded Draco bytes (PlayedFrame.encoded points
// into the texture's mmap or the shared MorphCache; encoding=weights: its <= 36-byte terms)
// behind a 36-byte prefix, into a per-stream
// buffer that is reused (no per-frame allocation in this code), then one sink write straight to
// the socket. Live streams write each frame as it is due, so at most one frame is buffered; a
// write that fails (client gone) ends the stream and frees its thread at once.
#pragma once
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "core/runtime/player.h"
#include "proto/stream.h"
#include "server/httplib_fwd.h"

namespace motex::server {

struct Metrics;

// Process-wide stop signal that paced streams can sleep on.
class Shutdown {
public:
    void trigger();
    bool stopping() const { return stopping_.load(); }
    // Sleeps until `t`, or until shortly after shutdown; returns stopping().
    bool sleep_until(std::chrono::steady_clock::time_point t);

private:
    std::atomic<bool> stopping_{false};
};

// Lateness of frame `b` of a batch whose first frame left `first_late` seconds after it was due:
// it went b periods early, so it is late only past that lead (StreamPlan::batch).
inline double batched_lateness(double first_late, double period, uint32_t b) {
    return std::max(0.0, first_late - b * period);
}

// FRAME header fields for a played frame.
proto::FrameHeader frame_header(const PlayedFrame& f);

// Bytes written to streams during the current request (for the request log; ConnectionContext).
uint64_t& thread_stream_bytes();

// A frame payload a gathering StreamWriter left where it is: its bytes belong at offset `at` of
// the writer's buffer (server/recorded_body.h).
struct GatherRef {
    size_t at = 0;
    std::span<const uint8_t> bytes;
};

class StreamWriter {
public:
    StreamWriter(httplib::DataSink& sink, Metrics& metrics);
    // Measuring writer: counts the bytes it would write (frames are not copied), writes nothing.
    StreamWriter() = default;
    // Buffering writer (server/pacer.h): messages go into the buffer given by set_buffer(), which
    // its owner sends; flush() is not used. Frames are still counted in `metrics`.
    explicit StreamWriter(Metrics& metrics) : metrics_(&metrics), buffering_(true) {}
    // Gathering writer: as a buffering one into `buffer`, but a frame payload of `min_ref` bytes
    // or more is not copied: it is noted in `refs`. Counts no frames (nothing is sent yet).
    StreamWriter(std::vector<uint8_t>& buffer, std::vector<GatherRef>& refs, size_t min_ref)
        : buffering_(true), buf_(&buffer), refs_(&refs), min_ref_(min_ref) {}
    ~StreamWriter();
    StreamWriter(const StreamWriter&) = delete;
    StreamWriter& operator=(const StreamWriter&) = delete;
    void set_buffer(std::vector<uint8_t>& buffer) { buf_ = &buffer; }
    uint64_t measured() const { return measured_; }

    // Queue messages into the buffer; flush() writes it. Each returns false once a write failed.
    void preamble_and_hello(const std::string& hello_json);
    // Delta: the first frame as a key, every later one as the delta from the previous.
    // Weights: the frame's terms (<= 36 bytes), never its positions; `frame_count` is the
    // texture's source frames.
    void set_encoding(proto::FrameEncoding e, uint32_t frame_count = 0) {
        encoding_ = e;
        frame_count_ = frame_count;
    }
    // Multiplexed streams: the instance every later FRAME, CURSOR and END carries (STREAM.md).
    void set_instance(uint16_t instance) { instance_ = instance; }
    void frame(const PlayedFrame& f);
    void cursor(const Cursor& c);
    // CURSOR (unless one was just sent for the same position) then END.
    void end(const char* reason, const Cursor& c, bool send_cursor = true);
    void error(const std::string& code, const std::string& message);
    bool flush();
    size_t buffered() const { return buf_->size(); }
    bool ok() const { return ok_; }
    // A live frame left `seconds` after it was due (motexd_stream_frame_lateness_seconds).
    void lateness(double seconds);

private:
    bool measuring() const { return !sink_ && !buffering_; }
    // FRAMEs go into motexd_frames_sent_total kCountEvery at a time, on flush() and at END: one
    // atomic add per frame was a cache line bounced between the cores for every frame of every
    // body. The counter lags a live stream by fewer than kCountEvery frames.
    static constexpr uint32_t kCountEvery = 32;
    void count_frames();
    uint32_t uncounted_ = 0;
    httplib::DataSink* sink_ = nullptr;   // null: measuring or buffering
    Metrics* metrics_ = nullptr;
    bool buffering_ = false;
    std::vector<uint8_t> own_;
    std::vector<uint8_t>* buf_ = &own_;
    std::vector<GatherRef>* refs_ = nullptr;   // gathering: payloads not copied
    size_t min_ref_ = 0;
    uint64_t measured_ = 0;
    bool ok_ = true;
    proto::FrameEncoding encoding_ = proto::FrameEncoding::Draco;
    uint32_t frame_count_ = 0;
    bool sent_frame_ = false;   // a key went out: deltas may follow
    uint16_t instance_ = 0;
    void stamp(size_t from);   // instance_ into the headers appended since buf_->size() was `from`
};

// What a stream plays and when it must stop early.
struct StreamPlan {
    std::function<const PlayedFrame&()> next;   // the player's next frame
    std::function<Cursor()> cursor;             // cursor for the frame after the last one returned
    std::function<const char*()> stop_reason;   // non-null: end now with this END reason
    std::string hello_json;
    uint64_t count = 0;   // frames to send; 0 = endless (live)
    double fps = 0;       // pacing; 0 = as fast as the socket takes it
    // Live streams: frames per write. A batch goes when its first frame is due, the others up to
    // (batch - 1) / fps early (the client plays them at their index's time): batch times fewer
    // sends and wake-ups per stream, the kernel's TCP path being most of a small frame's cost.
    uint32_t batch = 1;
    uint32_t cursor_every = 30;                                    // frames between CURSOR messages
    proto::FrameEncoding encoding = proto::FrameEncoding::Draco;   // delta: the texture has a grid
    uint32_t frame_count = 0;                                      // the texture's source frames (weights)
    std::shared_ptr<void> holds;   // what must live as long as the stream (its slot, a session claim)
    // A multiplexed stream (STREAM.md): one plan per instance, written by a pacer, each tick's
    // frames in one chunk, each message tagged with its lane's position. Empty: a single stream
    // (this plan's own next/cursor). A multiplexed plan's stop_reason ends every lane.
    std::vector<std::shared_ptr<const StreamPlan>> lanes;

    bool live() const { return fps > 0 && count == 0; }
    bool multiplexed() const { return !lanes.empty(); }
};

// Runs a whole stream on `sink`; calls sink.done() when it ends cleanly. Returns false if the
// client went away (a write failed).
bool run_stream(httplib::DataSink& sink, const StreamPlan& plan, Metrics& metrics, Shutdown& shutdown);
// A live stream (plan.live()): on a connection a pacer may take (ConnectionContext::can_detach),
// writes the preamble and HELLO, marks the connection detached with `plan` and returns false,
// so httplib stops and the connection loop hands the socket to a pacer (server/pacer.h);
// elsewhere (--pacers 0) runs the whole stream on this thread as run_stream does.
bool run_live(httplib::DataSink& sink, std::shared_ptr<const StreamPlan> plan, Metrics& metrics, Shutdown& shutdown);
// The exact number of bytes run_stream would write for `plan` (for a Content-Length), without
// copying frames. `plan` must be a finite stream with its own player.
uint64_t measure_stream(const StreamPlan& plan);

}   // namespace motex::server
