#include "server/recorded_body.h"

#include <algorithm>
#include <cassert>
#include <cstring>
#include <httplib.h>

#include "core/runtime/morph_cache.h"
#include "server/frames_response.h"
#include "server/metrics.h"
#include "server/streaming.h"

namespace motex::server {

namespace {

iovec part(const uint8_t* p, size_t n) { return {const_cast<uint8_t*>(p), n}; }

// Prefixes, cursors and small payloads: ~64 bytes a frame.
size_t own_bytes(uint64_t n, size_t hello_bytes) { return size_t(n) * 64 + hello_bytes + 256; }

// own[from, to) then each ref in turn, with the own bytes between them.
void lay_out(RecordedBody& b, const std::vector<GatherRef>& refs) {
    b.parts.reserve(refs.size() * 2 + 1);
    size_t from = 0;
    for (const GatherRef& r : refs) {
        if (r.at > from) b.parts.push_back(part(b.own.data() + from, r.at - from));
        b.parts.push_back(part(r.bytes.data(), r.bytes.size()));
        from = r.at;
    }
    if (b.own.size() > from) b.parts.push_back(part(b.own.data() + from, b.own.size() - from));
    b.length = b.own.size();
    for (const GatherRef& r : refs) b.length += r.bytes.size();
}

}   // namespace

bool RecordingBudget::take(size_t bytes) {
    size_t used = used_.load(std::memory_order_relaxed);
    do {
        if (bytes > limit_ || used > limit_ - bytes) return false;
    } while (!used_.compare_exchange_weak(used, used + bytes, std::memory_order_relaxed));
    return true;
}

size_t recording_bytes(uint64_t n, size_t hello_bytes) {
    return own_bytes(n, hello_bytes) + (size_t(n) * 2 + 1) * sizeof(iovec) + size_t(n) * sizeof(GatherRef);
}

void RecordedBody::copy(uint64_t offset, size_t size, uint8_t* out) const {
    each_span(offset, size, [&](const uint8_t* p, size_t n) {
        std::memcpy(out, p, n);
        out += n;
        return true;
    });
}

// The loop of play_stream for a finite, unpaced plan (as PlayedBody's), with a gathering writer.
std::shared_ptr<const RecordedBody> record_frames(std::shared_ptr<const MotionTexture> texture,
                                                  std::shared_ptr<Player> player, const std::string& hello_json,
                                                  uint64_t n, proto::FrameEncoding encoding,
                                                  const std::shared_ptr<RecordingBudget>& budget) {
    assert(&player->texture() == texture.get());
    auto body = std::make_shared<RecordedBody>();
    if (budget) {
        const size_t bytes = recording_bytes(n, hello_json.size());
        if (!budget->take(bytes)) return nullptr;
        body->budget = budget;
        body->reserved = bytes;
    }
    const std::shared_ptr<const StreamPlan> plan = frames_plan(player, hello_json, n, encoding);
    body->holds.push_back(std::move(texture));
    std::vector<GatherRef> refs;
    refs.reserve(size_t(n));
    body->own.reserve(own_bytes(n, plan->hello_json.size()));
    {
        StreamWriter w(body->own, refs, kMinGathered);
        w.set_encoding(plan->encoding, plan->frame_count);
        w.preamble_and_hello(plan->hello_json);
        const uint32_t cursor_every = std::max<uint32_t>(1, plan->cursor_every);
        const MorphFrames* held = nullptr;
        bool cursor_just_sent = false;
        for (uint64_t sent = 0; sent < n;) {
            w.frame(player->next());
            // The frame's bytes may live in its transition's cached frames: keep them.
            if (const auto& owner = player->frame_owner(); owner && owner.get() != held) {
                held = owner.get();
                body->holds.push_back(owner);
            }
            ++sent;
            cursor_just_sent = sent % cursor_every == 0;
            if (cursor_just_sent) w.cursor(player->cursor());
        }
        body->end = player->cursor();
        w.end(proto::kEndComplete, body->end, !cursor_just_sent);
    }
    body->frames = n;
    lay_out(*body, refs);
    return body;
}

namespace {

class RecordedSource final : public BodySource {
public:
    RecordedSource(std::shared_ptr<const RecordedBody> b, Metrics& metrics) : b_(std::move(b)), metrics_(metrics) {}

    std::span<const iovec> next(size_t max) override {
        const size_t from = i_;
        for (size_t bytes = 0; i_ < b_->parts.size() && bytes < max && i_ - from < kSendIovecs; ++i_)
            bytes += b_->parts[i_].iov_len;
        if (i_ == b_->parts.size() && !counted_) {
            metrics_.frames_sent += b_->frames;
            counted_ = true;
        }
        return {b_->parts.data() + from, i_ - from};
    }

private:
    std::shared_ptr<const RecordedBody> b_;
    Metrics& metrics_;
    size_t i_ = 0;
    bool counted_ = false;
};

}   // namespace

std::unique_ptr<BodySource> recorded_source(std::shared_ptr<const RecordedBody> body, Metrics& metrics) {
    return std::make_unique<RecordedSource>(std::move(body), metrics);
}

bool write_recorded(httplib::DataSink& sink, const RecordedBody& body, uint64_t offset, uint64_t length,
                    Metrics& metrics) {
    if (offset > body.length || length > body.length - offset) return false;
    std::vector<uint8_t> buf;
    buf.reserve(size_t(std::min<uint64_t>(length, kBodyPiece)));
    const auto flush = [&] {
        if (buf.empty()) return true;
        if (!sink.write(reinterpret_cast<const char*>(buf.data()), buf.size())) return false;
        metrics.sent_bytes += buf.size();
        thread_stream_bytes() += buf.size();
        buf.clear();
        return true;
    };
    if (!body.each_span(offset, length,
                        [&](const uint8_t* p, size_t n) {
                            buf.insert(buf.end(), p, p + n);
                            return buf.size() < kBodyPiece || flush();
                        }) ||
        !flush())
        return false;
    if (offset == 0 && length == body.length) metrics.frames_sent += body.frames;
    return true;
}

}   // namespace motex::server
