// A frames?n=N body recorded in one player pass: the bytes motexd writes itself (preamble,
// HELLO, FRAME prefixes, CURSOR, END, payloads under kMinGathered) in one buffer, and every other
// frame payload left where it already lives (the texture's mmap, the MorphCache's frames), held
// for as long as the body is. It gives the Content-Length and the end cursor for the head, and
// goes to the socket as iovecs, so the frame bytes are copied once, by the kernel's sendmsg,
// instead of played twice (measure, then write) and copied into a buffer on the way.
//
// The bytes are exactly run_stream's for the same plan (tests/test_recorded_body.cpp). Bodies
// longer than kRecordedFrames frames take the two-pass path: a record costs ~40 bytes a frame and
// pins the morph frames it points at.
#pragma once
#include <algorithm>
#include <atomic>
#include <cassert>
#include <cstdint>
#include <memory>
#include <string>
#include <sys/uio.h>
#include <vector>

#include "core/runtime/cursor.h"
#include "core/runtime/player.h"
#include "proto/stream.h"
#include "server/body_source.h"
#include "server/httplib_fwd.h"

namespace motex::server {

struct Metrics;

inline constexpr uint64_t kRecordedFrames = 4096;
// Smaller payloads (a weights frame's terms, a small delta) are copied: an iovec costs the
// kernel about as much as copying a few hundred bytes.
inline constexpr size_t kMinGathered = 512;

// What the recordings in flight may hold of their own (buffer, part list; not the frames they
// point at, which the texture and the MorphCache hold anyway unless evicted meanwhile). A
// recording past it is not made: the caller plays the body twice instead, as for longer bodies.
class RecordingBudget {
public:
    explicit RecordingBudget(size_t bytes) : limit_(bytes) {}
    // Reserves `bytes`; false (and nothing reserved) past the limit.
    bool take(size_t bytes);
    void give(size_t bytes) { used_.fetch_sub(bytes, std::memory_order_relaxed); }
    size_t used() const { return used_.load(std::memory_order_relaxed); }

private:
    const size_t limit_;
    std::atomic<size_t> used_{0};
};

// The bytes a recording of `n` frames reserves: its buffer (prefixes, cursors, small payloads)
// and its part list, as sized up front.
size_t recording_bytes(uint64_t n, size_t hello_bytes);

struct RecordedBody {
    RecordedBody() = default;
    RecordedBody(const RecordedBody&) = delete;
    RecordedBody& operator=(const RecordedBody&) = delete;
    ~RecordedBody() {
        if (budget) budget->give(reserved);
    }

    std::vector<uint8_t> own;                         // what motexd wrote itself
    std::vector<iovec> parts;                         // the whole body in order, no empty part
    std::vector<std::shared_ptr<const void>> holds;   // the texture and the morph frames parts point into
    uint64_t length = 0;                              // the sum of parts: the Content-Length
    uint64_t frames = 0;                              // FRAME messages (metrics, once sent)
    Cursor end;                                       // after the last frame: X-Motex-Cursor
    std::shared_ptr<RecordingBudget> budget;          // given `reserved` back when the body goes
    size_t reserved = 0;

    // Bytes [offset, offset + size) of the body, which must lie within it, to `out`.
    void copy(uint64_t offset, size_t size, uint8_t* out) const;
    // The same bytes as the pieces of parts they lie in, in order, to `f(const uint8_t*, size_t)`;
    // stops, returning false, when f does.
    template <class F>
    bool each_span(uint64_t offset, uint64_t size, F&& f) const {
        assert(offset <= length && size <= length - offset);
        const uint64_t stop = offset + size;
        uint64_t at = 0;   // body offset of the part
        for (const iovec& p : parts) {
            if (at >= stop) break;
            const uint64_t end = at + p.iov_len;
            if (end > offset) {
                const size_t from = size_t(std::max(offset, at) - at), to = size_t(std::min(stop, end) - at);
                if (!f(static_cast<const uint8_t*>(p.iov_base) + from, to - from)) return false;
            }
            at = end;
        }
        return true;
    }
};

// Plays `n` frames of `player` (which plays `texture`) as frames_plan() sets it up for `encoding`.
// With a `budget`, null when it has no room for recording_bytes(n, ...) (nothing is played).
std::shared_ptr<const RecordedBody> record_frames(std::shared_ptr<const MotionTexture> texture,
                                                  std::shared_ptr<Player> player, const std::string& hello_json,
                                                  uint64_t n, proto::FrameEncoding encoding,
                                                  const std::shared_ptr<RecordingBudget>& budget = nullptr);

// The body for a pacer or start_whole_body: its parts, about the bytes asked for (at most
// kSendIovecs parts) at a time; counts
// its frames in `metrics` once the last part is taken.
std::unique_ptr<BodySource> recorded_source(std::shared_ptr<const RecordedBody> body, Metrics& metrics);

// Bytes [offset, offset + length) on a worker (a Range, or a connection no pacer takes), in
// writes of up to kBodyPiece. False if the client went away.
bool write_recorded(httplib::DataSink& sink, const RecordedBody& body, uint64_t offset, uint64_t length,
                    Metrics& metrics);

}   // namespace motex::server
