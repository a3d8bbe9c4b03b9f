#include "server/frames_response.h"

#include <httplib.h>

#include "core/runtime/cursor.h"
#include "server/api_common.h"
#include "server/body_source.h"
#include "server/ranged_body.h"
#include "server/recorded_body.h"
#include "server/request_head.h"

namespace motex::server {

void set_stream_headers(httplib::Response& res, const StreamHeaders& h) {
    res.set_header("X-Motex-Cursor", h.cursor);
    if (h.next_index) res.set_header("X-Motex-Next-Index", std::to_string(*h.next_index));
    if (h.seed) res.set_header("X-Motex-Seed", std::to_string(*h.seed));
    res.set_header("X-Motex-Start-Index", std::to_string(h.start_index));
    res.set_header("X-Motex-Version", h.version);
    if (h.live) res.set_header("Cache-Control", "no-store");
}

namespace {

// A finite plan over its own player.
std::shared_ptr<StreamPlan> player_plan(std::shared_ptr<Player> player, const std::string& hello_json, uint64_t count,
                                        double fps, double cursor_fps, proto::FrameEncoding encoding) {
    auto plan = std::make_shared<StreamPlan>();
    plan->next = [player]() -> const PlayedFrame& { return player->next(); };
    plan->cursor = [player] { return player->cursor(); };
    plan->hello_json = hello_json;
    plan->count = count;
    plan->fps = fps;
    plan->cursor_every = frames_per_second(cursor_fps);
    plan->encoding = encoding;
    plan->frame_count = player->texture().frame_count();
    return plan;
}

// A cached body: one write (server/response_cache.h) of the part asked for.
bool write_cached(httplib::DataSink& sink, const CachedResponse& r, size_t offset, size_t length, Metrics& metrics) {
    if (offset > r.body.size() || length > r.body.size() - offset) return false;
    if (!sink.write(reinterpret_cast<const char*>(r.body.data() + offset), length)) return false;
    metrics.sent_bytes += length;
    if (offset == 0 && length == r.body.size()) metrics.frames_sent += r.frames;
    thread_stream_bytes() += length;
    return true;
}

}   // namespace

std::shared_ptr<StreamPlan> frames_plan(std::shared_ptr<Player> player, const std::string& hello_json, uint64_t n,
                                        proto::FrameEncoding encoding) {
    player->set_frame_data(encoding != proto::FrameEncoding::Weights);
    player->set_delta_frames(encoding == proto::FrameEncoding::Delta);
    const double fps = player->texture().fps();
    return player_plan(std::move(player), hello_json, n, 0, fps, encoding);
}

namespace {

// After the response head an error can only be logged and end the response.
template <class Log, class Run>
bool logging_errors(const Log& log, Run run) {
    try {
        return run();
    } catch (const std::exception& ex) {
        log("stream error: " + std::string(ex.what()));
        return false;
    }
}

}   // namespace

bool FramesResponder::run_logged(httplib::DataSink& sink, const StreamPlan& plan) {
    return logging_errors(d_.log, [&] { return run_stream(sink, plan, d_.metrics, d_.shutdown); });
}

bool FramesResponder::run_live_logged(httplib::DataSink& sink, std::shared_ptr<const StreamPlan> plan) {
    return logging_errors(d_.log, [&] { return run_live(sink, std::move(plan), d_.metrics, d_.shutdown); });
}

void FramesResponder::serve_cached(httplib::Response& res, std::shared_ptr<const CachedResponse> hit,
                                   uint64_t start_index, const std::string& version, std::shared_ptr<StreamSlot> slot) {
    set_stream_headers(res, StreamHeaders::frames(hit->end_cursor, hit->next_index, start_index, version));
    set_ranged_body(
        res, hit->body.size(), proto::kContentType,
        [this, hit, slot](uint64_t offset, uint64_t length, httplib::DataSink& sink) {
            if (offset == 0 && length == hit->body.size() &&
                start_whole_body(
                    length, [&] { return cached_body(hit, d_.metrics); }, slot, d_.writers, d_.metrics))
                return false;
            WriterGate::Hold writing(d_.writers);
            return write_cached(sink, *hit, size_t(offset), size_t(length), d_.metrics);
        },
        d_.max_ranges);
}

// Up to kRecordedFrames frames, one recording pass (server/recorded_body.h) gives the length, the
// end cursor and the body's parts. Longer bodies, and any while the recordings in flight fill
// --recorded-bodies-bytes: a first, measuring pass (no frame copies) gives the exact length and
// the final cursor for the headers, and a second one writes the body.
// Either way the body goes to the socket as it is, with no chunk framing.
void FramesResponder::frames(httplib::Response& res, std::shared_ptr<const MotionTexture> tex, const Cursor& start,
                             int64_t n, const proto::Hello& hello, std::shared_ptr<StreamSlot> slot) {
    const std::string hello_json = hello.dump();
    const proto::FrameEncoding encoding = *proto::parse_encoding(hello.encoding);
    ResponseCache* cache = d_.responses && d_.responses->enabled() ? d_.responses : nullptr;
    std::string key;
    if (cache) {
        key = encode_cursor(start) + '\n' + hello_json;
        if (auto hit = cache->get(key)) {
            serve_cached(res, std::move(hit), start.index, tex->version(), slot);
            return;
        }
    }
    std::shared_ptr<const RecordedBody> body;
    if (uint64_t(n) <= kRecordedFrames)
        body = record_frames(tex, make_player(tex, d_.morph_cache, start, 0), hello_json, uint64_t(n), encoding,
                             recordings_);
    (body ? d_.metrics.bodies_recorded : d_.metrics.bodies_played_twice).fetch_add(1, std::memory_order_relaxed);
    if (body) {
        const bool ranged = request_context().range.has_value();
        if (auto capture = cache && !ranged ? cache->admit(key, body->length) : nullptr) {
            // Second request for this body: the next ones get a copy, made now.
            auto entry = std::make_shared<CachedResponse>();
            entry->body.reserve(size_t(body->length));
            body->each_span(0, body->length, [&](const uint8_t* p, size_t l) {
                entry->body.insert(entry->body.end(), p, p + l);
                return true;
            });
            entry->end_cursor = encode_cursor(body->end);
            entry->next_index = body->end.index;
            entry->frames = body->frames;
            cache->put(key, entry);
            serve_cached(res, std::move(entry), start.index, tex->version(), slot);
            return;
        }
        set_stream_headers(
            res, StreamHeaders::frames(encode_cursor(body->end), body->end.index, start.index, tex->version()));
        set_ranged_body(
            res, body->length, proto::kContentType,
            [this, body, slot](uint64_t offset, uint64_t length, httplib::DataSink& sink) {
                if (offset == 0 && length == body->length &&
                    start_whole_body(
                        length, [&] { return recorded_source(body, d_.metrics); }, slot, d_.writers, d_.metrics))
                    return false;
                WriterGate::Hold writing(d_.writers);
                return write_recorded(sink, *body, offset, length, d_.metrics);
            },
            d_.max_ranges);
        return;
    }
    // Plays the frames from `start`: once to measure the body, then once per provider call
    // (httplib calls it once, or once per range of a Range request).
    auto new_plan = [this, tex, start, n, hello_json, encoding] {
        return frames_plan(make_player(tex, d_.morph_cache, start, 0), hello_json, uint64_t(n), encoding);
    };
    auto counter = new_plan();
    const uint64_t length = measure_stream(*counter);
    const Cursor end = counter->cursor();
    set_stream_headers(res, StreamHeaders::frames(encode_cursor(end), end.index, start.index, tex->version()));
    // Range requests never fill the cache (their body is not the whole one).
    const bool ranged = request_context().range.has_value();
    std::shared_ptr<void> capture = cache && !ranged ? cache->admit(key, length) : nullptr;
    if (!capture) {
        set_ranged_body(
            res, length, proto::kContentType,
            [this, new_plan, slot, length](uint64_t offset, uint64_t part, httplib::DataSink& sink) {
                if (offset == 0 && part == length &&
                    start_whole_body(
                        length, [&] { return played_body(new_plan(), d_.metrics); }, slot, d_.writers, d_.metrics))
                    return false;
                WriterGate::Hold writing(d_.writers);   // waits its turn to write
                auto plan = new_plan();
                if (offset == 0 && part == length) return run_logged(sink, *plan);
                return write_window(sink, offset, part, [&](httplib::DataSink& w) { return run_logged(w, *plan); });
            },
            d_.max_ranges);
        return;
    }
    // Second request for this body: keep a copy of what goes out for the next ones.
    auto entry = std::make_shared<CachedResponse>();
    entry->end_cursor = encode_cursor(end);
    entry->next_index = end.index;
    entry->frames = uint64_t(n);
    res.set_content_provider(
        length, proto::kContentType,
        [this, new_plan, slot, cache, key, entry, length, capture](size_t offset, size_t part,
                                                                   httplib::DataSink& sink) {
            if (offset != 0 || part != length) {   // a range: not the whole body
                WriterGate::Hold writing(d_.writers);
                auto plan = new_plan();
                return write_window(sink, offset, part, [&](httplib::DataSink& w) { return run_logged(w, *plan); });
            }
            entry->body.reserve(length);
            // Cached before the last bytes go out: a client that asks again as soon as it has
            // them must find the entry.
            const auto keep = [entry, cache, key, length](const uint8_t* d, size_t l) {
                entry->body.insert(entry->body.end(), d, d + l);
                if (entry->body.size() == length) cache->put(key, entry);
            };
            const auto capturing = [&] {
                return played_body(new_plan(), d_.metrics,
                                   [keep](std::span<const uint8_t> piece) { keep(piece.data(), piece.size()); });
            };
            if (start_whole_body(
                    length, capturing,
                    std::make_shared<std::pair<std::shared_ptr<void>, std::shared_ptr<void>>>(slot, capture),
                    d_.writers, d_.metrics))
                return false;
            WriterGate::Hold writing(d_.writers);
            auto plan = new_plan();
            httplib::DataSink tee;
            tee.write = [&](const char* d, size_t l) {
                keep(reinterpret_cast<const uint8_t*>(d), l);
                return sink.write(d, l);
            };
            tee.is_writable = sink.is_writable;
            return run_logged(tee, *plan);
        });
}

void FramesResponder::live(httplib::Response& res, std::shared_ptr<Player> player, std::shared_ptr<Entry> entry,
                           const proto::Hello& hello, std::shared_ptr<StreamSlot> slot) {
    const Cursor start = player->cursor();
    set_stream_headers(res, StreamHeaders::live_stream(encode_cursor(start), start.index, hello.version, start.seed));
    auto plan = player_plan(player, hello.dump(), 0, hello.fps, hello.fps, *proto::parse_encoding(hello.encoding));
    plan->batch = hello.batch;
    plan->stop_reason = [entry]() -> const char* { return entry->removed ? proto::kEndTextureRemoved : nullptr; };
    plan->holds = slot;   // a pacer may own the plan after this response is gone
    res.set_chunked_content_provider(
        proto::kContentType, [this, plan](size_t, httplib::DataSink& sink) { return run_live_logged(sink, plan); });
}

void FramesResponder::live_mux(httplib::Response& res, std::shared_ptr<StreamPlan> mux, std::shared_ptr<Entry> entry,
                               const proto::Hello& hello, std::string hello_json, std::shared_ptr<StreamSlot> slot) {
    set_stream_headers(res,
                       StreamHeaders::live_stream(encode_cursor(mux->lanes.front()->cursor()), hello.start_index,
                                                  hello.version, hello.seed));
    mux->hello_json = std::move(hello_json);
    mux->fps = hello.fps;
    mux->cursor_every = frames_per_second(hello.fps);
    mux->batch = hello.batch;
    mux->encoding = *proto::parse_encoding(hello.encoding);
    mux->frame_count = entry->texture->frame_count();
    mux->stop_reason = [entry]() -> const char* { return entry->removed ? proto::kEndTextureRemoved : nullptr; };
    mux->holds = slot;
    res.set_chunked_content_provider(
        proto::kContentType, [this, mux](size_t, httplib::DataSink& sink) { return run_live_logged(sink, mux); });
}

void FramesResponder::live(httplib::Response& res, std::shared_ptr<SessionClaim> claim, const Cursor& start,
                           const proto::Hello& hello, std::shared_ptr<StreamSlot> slot) {
    Session* s = &**claim;   // alive while the claim is: the provider holds it
    set_stream_headers(res, StreamHeaders::live_stream(encode_cursor(start), start.index, hello.version, s->seed));
    auto plan = std::make_shared<StreamPlan>();
    // Only this stream calls next() while it holds the claim; the frame stays valid until our next call.
    plan->next = [s]() -> const PlayedFrame& { return s->next(); };
    plan->cursor = [s] { return s->cursor(); };
    plan->stop_reason = [s]() -> const char* {
        if (s->closed) return proto::kEndSessionClosed;
        if (s->entry->removed) return proto::kEndTextureRemoved;
        return nullptr;
    };
    plan->hello_json = hello.dump();
    plan->fps = hello.fps;
    plan->cursor_every = frames_per_second(hello.fps);
    plan->batch = hello.batch;
    plan->encoding = *proto::parse_encoding(hello.encoding);
    plan->frame_count = s->entry->texture->frame_count();
    // What the stream holds goes with its plan (to a pacer, which may outlive this response).
    plan->holds = std::make_shared<std::pair<std::shared_ptr<StreamSlot>, std::shared_ptr<SessionClaim>>>(
        std::move(slot), std::move(claim));
    res.set_chunked_content_provider(
        proto::kContentType, [this, plan](size_t, httplib::DataSink& sink) { return run_live_logged(sink, plan); });
}

}   // namespace motex::server
