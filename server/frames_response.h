// Response bodies made of motex streams (proto/STREAM.md): the one place that turns a player or
// a session into a StreamPlan and sets the X-Motex-* headers that describe a stream.
//
//   - frames(): N frames as one response with a Content-Length and Range support; a body asked
//     for before (same start cursor and HELLO) comes from the ResponseCache.
//   - live(): an endless, paced stream of a texture player or of a session's player.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/runtime/morph_cache.h"
#include "core/runtime/player.h"
#include "proto/hello.h"
#include "server/httplib_fwd.h"
#include "server/library.h"
#include "server/metrics.h"
#include "server/recorded_body.h"
#include "server/response_cache.h"
#include "server/sessions.h"
#include "server/streaming.h"
#include "server/writer_gate.h"

namespace motex::server {

// The X-Motex-* headers of a stream response (proto/openapi.yaml).
struct StreamHeaders {
    std::string cursor;                   // X-Motex-Cursor: the end (frames) or the start (live)
    std::optional<uint64_t> next_index;   // X-Motex-Next-Index (frames)
    uint64_t start_index = 0;             // X-Motex-Start-Index
    std::string version;                  // X-Motex-Version
    std::optional<uint64_t> seed;         // X-Motex-Seed, when the caller has not set it
    bool live = false;                    // Cache-Control: no-store

    // A finite body: the cursor and index after its last frame.
    static StreamHeaders frames(std::string end_cursor, uint64_t next_index, uint64_t start_index,
                                std::string version) {
        return {std::move(end_cursor), next_index, start_index, std::move(version), std::nullopt, false};
    }
    // A live stream: the cursor it starts at, and its seed.
    static StreamHeaders live_stream(std::string start_cursor, uint64_t start_index, std::string version,
                                     uint64_t seed) {
        return {std::move(start_cursor), std::nullopt, start_index, std::move(version), seed, true};
    }
};
void set_stream_headers(httplib::Response& res, const StreamHeaders& h);

// The plan of a frames?n=N body from `player`'s position: the player set for `encoding` (frame
// data, delta frames), `n` frames unpaced, a CURSOR every second of the texture's frames. What
// FramesResponder::frames records (server/recorded_body.h) or, for long bodies, plays twice (to
// measure, then to write), and what bench_body times.
std::shared_ptr<StreamPlan> frames_plan(std::shared_ptr<Player> player, const std::string& hello_json, uint64_t n,
                                        proto::FrameEncoding encoding);

class FramesResponder {
public:
    struct Deps {
        Metrics& metrics;
        Shutdown& shutdown;
        std::shared_ptr<MorphCache> morph_cache;
        WriterGate* writers = nullptr;        // bounds concurrent frames bodies; null: no bound
        ResponseCache* responses = nullptr;   // repeated frames responses; null: none
        size_t max_ranges = 16;
        std::function<void(const std::string&)> log;
        size_t recorded_bodies_bytes = size_t(64) << 20;   // --recorded-bodies-bytes
    };
    explicit FramesResponder(Deps deps)
        : d_(std::move(deps)), recordings_(std::make_shared<RecordingBudget>(d_.recorded_bodies_bytes)) {}

    // N frames of `tex` from `start`. `slot` is held until the body is written.
    void frames(httplib::Response& res, std::shared_ptr<const MotionTexture> tex, const Cursor& start, int64_t n,
                const proto::Hello& hello, std::shared_ptr<StreamSlot> slot);
    // A live stream of `player`, which plays `entry` (ends with texture_removed when it goes).
    void live(httplib::Response& res, std::shared_ptr<Player> player, std::shared_ptr<Entry> entry,
              const proto::Hello& hello, std::shared_ptr<StreamSlot> slot);
    // A multiplexed live stream (STREAM.md): `mux`'s lanes, one per instance, all of `entry`
    // (every lane ends with texture_removed when it goes); `hello` is instance 0's, for the headers.
    void live_mux(httplib::Response& res, std::shared_ptr<StreamPlan> mux, std::shared_ptr<Entry> entry,
                  const proto::Hello& hello, std::string hello_json, std::shared_ptr<StreamSlot> slot);
    // A live stream of a claimed session's player (ends when the session closes).
    void live(httplib::Response& res, std::shared_ptr<SessionClaim> claim, const Cursor& start,
              const proto::Hello& hello, std::shared_ptr<StreamSlot> slot);

private:
    // A body from the ResponseCache (whole, or the ranges asked for).
    void serve_cached(httplib::Response& res, std::shared_ptr<const CachedResponse> hit, uint64_t start_index,
                      const std::string& version, std::shared_ptr<StreamSlot> slot);
    // A stream's body: errors after the headers went out can only be logged and end the response.
    bool run_logged(httplib::DataSink& sink, const StreamPlan& plan);
    // A live stream's body: handed to a pacer after its HELLO when the connection has them.
    bool run_live_logged(httplib::DataSink& sink, std::shared_ptr<const StreamPlan> plan);
    Deps d_;
    std::shared_ptr<RecordingBudget> recordings_;   // recorded frames bodies in flight (a body may outlive this)
};

}   // namespace motex::server
