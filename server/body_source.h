// The body of a frames?n=N response as a sequence of pieces, for a writer that sends it as its
// socket drains (a pacer, server/pacer_body.h) instead of a worker thread writing it whole.
//
// A played body replays exactly what run_stream writes for the same finite plan (preamble,
// HELLO, FRAMEs with a CURSOR every cursor_every frames, CURSOR + END "complete"), so its length
// is the Content-Length measure_stream gave; a cached body is a window over bytes already made;
// a recorded body (server/recorded_body.h) is its buffer and the frame payloads it points at.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <sys/uio.h>
#include <vector>

#include "server/response_cache.h"
#include "server/streaming.h"

namespace motex::server {

struct Metrics;
class WriterGate;

class BodySource {
public:
    virtual ~BodySource() = default;
    // The next bytes of the body, in order, as one or more non-empty iovecs (at most
    // kSendIovecs): about `max` bytes (whole messages, so one large frame may exceed it), none at
    // the end. Valid until the next call.
    virtual std::span<const iovec> next(size_t max) = 0;
};

// A finite, unpaced plan with its own player. `tee`, if set, sees every piece before it is
// returned (the response cache's capture).
std::unique_ptr<BodySource> played_body(std::shared_ptr<const StreamPlan> plan, Metrics& metrics,
                                        std::function<void(std::span<const uint8_t>)> tee = {});
// The whole of a cached body; counts its frames in `metrics` once the last piece is taken.
std::unique_ptr<BodySource> cached_body(std::shared_ptr<const CachedResponse> response, Metrics& metrics);

// A frames body handed from its worker to a pacer after the response head
// (ConnectionContext::detached_body): the pacer writes the rest, then gives a keep-alive
// connection back to the HTTP server. The worker may have sent the start of it already (what
// the socket took at once, under a writer slot it passes on: `holding`).
// Bytes a body that copies (a played body's buffer, a worker's write) holds at a time.
inline constexpr size_t kBodyPiece = size_t(128) << 10;
// Bytes and iovecs (IOV_MAX) a send asks its source for: sources that point at bytes where they
// already live (recorded, cached) give this much to one sendmsg, so a lone reader's 800 KB body is
// one call, not seven; every call pushes its segments through TCP and, on loopback, the reader's
// receive path, on this thread (BENCHMARKS.md "Frames serving"). A played body still fills at
// most kBodyPiece.
inline constexpr size_t kSendPiece = size_t(1) << 20;
inline constexpr size_t kSendIovecs = 1024;

enum class BodySend {
    Done,         // every byte went to the kernel
    WouldBlock,   // the socket is full
    Failed,       // the client is gone
    Yield,        // `max_pieces` pieces went: more next turn
};

struct DetachedBody {
    std::unique_ptr<BodySource> source;
    uint64_t length = 0;            // Content-Length: the bytes `source` yields
    bool keep_alive = false;        // set by the connection loop: serve the next request after it
    size_t served = 0;              // requests this connection has had, this one included
    std::shared_ptr<void> holds;    // what lives as long as the body (its stream slot, a capture)
    std::span<const iovec> piece;   // the source's current piece: from byte `off` of piece[at] on, not sent
    size_t at = 0;
    size_t off = 0;
    uint64_t sent = 0;      // body bytes the worker sent
    bool holding = false;   // a writer slot comes with it (or there is no gate)

    // Sends from where the body stopped, fetching at most `max_pieces` new pieces (0: no limit),
    // without blocking; counts what goes in `sent`, metrics.sent_bytes and `stream_bytes`.
    BodySend send_some(int fd, Metrics& metrics, uint64_t& stream_bytes, int max_pieces = 0);
};

// A whole frames body, on the worker that wrote its head, on a connection with pacers and no
// request buffered behind this one (the pacer would not see it): takes a writer slot if one is
// free at once and sends what the socket takes now, without blocking. Finished: the connection
// goes on from this worker (ConnectionContext::body_written). Otherwise the body, with whatever
// slot it holds, goes to a pacer (ConnectionContext::detached_body). True: handled either way,
// so the content provider returns false and httplib stops; false: write it as before.
bool start_whole_body(uint64_t length, const std::function<std::unique_ptr<BodySource>()>& make,
                      std::shared_ptr<void> holds, WriterGate* gate, Metrics& metrics);

}   // namespace motex::server
