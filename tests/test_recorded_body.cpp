// A recorded frames body (server/recorded_body.h) is byte for byte what run_stream writes for the
// same plan, and its parts stay valid while the morph cache they point into moves on.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdint>
#include <httplib.h>
#include <random>
#include <string>
#include <vector>

#include "core/runtime/morph_cache.h"
#include "core/runtime/player.h"
#include "server/api_common.h"
#include "server/frames_response.h"
#include "server/metrics.h"
#include "server/recorded_body.h"
#include "server/streaming.h"
#include "tests/test_support.h"

using namespace motex;
using namespace motex::server;

namespace {

const std::string kHello = R"({"test":"recorded"})";

// What run_stream writes for frames?n=N from `seed`, through a real DataSink.
std::vector<uint8_t> streamed(std::shared_ptr<const MotionTexture> tex, std::shared_ptr<MorphCache> cache,
                              uint64_t seed, uint64_t n, proto::FrameEncoding e, Cursor* end = nullptr) {
    auto player = std::make_shared<Player>(tex, cache, seed);
    auto plan = frames_plan(player, kHello, n, e);
    std::vector<uint8_t> out;
    httplib::DataSink sink;
    sink.write = [&](const char* d, size_t l) {
        out.insert(out.end(), d, d + l);
        return true;
    };
    sink.is_writable = [] { return true; };
    sink.done = [] {};
    Metrics metrics;
    Shutdown shutdown;
    REQUIRE(run_stream(sink, *plan, metrics, shutdown));
    if (end) *end = player->cursor();
    return out;
}

std::shared_ptr<const RecordedBody> record(std::shared_ptr<const MotionTexture> tex, std::shared_ptr<MorphCache> cache,
                                           uint64_t seed, uint64_t n, proto::FrameEncoding e) {
    return record_frames(tex, std::make_shared<Player>(tex, cache, seed), kHello, n, e);
}

std::vector<uint8_t> parts_of(const RecordedBody& b) {
    std::vector<uint8_t> out;
    for (const iovec& p : b.parts) {
        REQUIRE(p.iov_len > 0);
        const auto* d = static_cast<const uint8_t*>(p.iov_base);
        out.insert(out.end(), d, d + p.iov_len);
    }
    return out;
}

// Everything a BodySource yields, piece by piece; `widest`: the most iovecs in one piece.
std::vector<uint8_t> drained(BodySource& s, size_t max, size_t* pieces, size_t* widest = nullptr) {
    std::vector<uint8_t> out;
    *pieces = 0;
    for (auto piece = s.next(max); !piece.empty(); piece = s.next(max)) {
        ++*pieces;
        if (widest) *widest = std::max(*widest, piece.size());
        for (const iovec& v : piece) {
            const auto* d = static_cast<const uint8_t*>(v.iov_base);
            out.insert(out.end(), d, d + v.iov_len);
        }
    }
    return out;
}

}   // namespace

TEST_CASE("a recorded body is run_stream's bytes, length and end cursor, in every encoding") {
    auto tex = test::demo_texture("flag");
    REQUIRE(tex->has_grid());
    auto cache = std::make_shared<MorphCache>();
    const uint64_t per_second = frames_per_second(tex->fps());
    for (auto e : {proto::FrameEncoding::Draco, proto::FrameEncoding::Delta, proto::FrameEncoding::Weights})
        for (uint64_t n : {uint64_t(1), per_second - 1, per_second, per_second + 1, uint64_t(300)})
            for (uint64_t seed : {1, 7, 12345}) {
                INFO("encoding " << int(e) << ", n " << n << ", seed " << seed);
                Cursor end;
                const auto want = streamed(tex, cache, seed, n, e, &end);
                const auto body = record(tex, cache, seed, n, e);
                CHECK(body->length == want.size());
                CHECK(body->frames == n);
                CHECK(encode_cursor(body->end) == encode_cursor(end));
                CHECK(parts_of(*body) == want);
                std::vector<uint8_t> copied(want.size());
                body->copy(0, copied.size(), copied.data());
                CHECK(copied == want);
                // Draco payloads are gathered, not copied: more parts than frames.
                if (e == proto::FrameEncoding::Draco && n > 1) CHECK(body->parts.size() > n);
                // Weights payloads are a few dozen bytes: all in motexd's own buffer.
                if (e == proto::FrameEncoding::Weights) CHECK(body->parts.size() == 1);
            }
}

TEST_CASE("a recorded body's windows, source pieces and worker writes are its bytes") {
    auto tex = test::demo_texture("flag");
    auto cache = std::make_shared<MorphCache>();
    const auto want = streamed(tex, cache, 99, 300, proto::FrameEncoding::Draco);
    const auto body = record(tex, cache, 99, 300, proto::FrameEncoding::Draco);
    REQUIRE(body->length == want.size());

    std::mt19937_64 rng(5);
    for (int i = 0; i < 200; ++i) {
        const size_t off = size_t(rng() % want.size()), len = size_t(rng() % (want.size() - off + 1));
        std::vector<uint8_t> got(len);
        body->copy(off, len, got.data());
        REQUIRE(std::equal(got.begin(), got.end(), want.begin() + ptrdiff_t(off)));
    }

    Metrics metrics;
    size_t pieces = 0;
    auto source = recorded_source(body, metrics);
    CHECK(drained(*source, kBodyPiece, &pieces) == want);
    CHECK(pieces == (want.size() + kBodyPiece - 1) / kBodyPiece);   // ~kBodyPiece bytes a piece
    CHECK(metrics.frames_sent == 300);                              // counted once, at the end
    // What a send asks for: the whole 800 KB body in one piece (one sendmsg), and never more
    // iovecs than one sendmsg takes, however many parts a body has.
    CHECK(drained(*recorded_source(body, metrics), kSendPiece, &pieces) == want);
    CHECK(pieces == 1);
    const auto longer = record(tex, cache, 99, 4000, proto::FrameEncoding::Draco);
    REQUIRE(longer->parts.size() > 2 * kSendIovecs);
    size_t widest = 0;
    CHECK(drained(*recorded_source(longer, metrics), SIZE_MAX, &pieces, &widest) ==
          streamed(tex, cache, 99, 4000, proto::FrameEncoding::Draco));
    CHECK(widest == kSendIovecs);
    CHECK(pieces == (longer->parts.size() + kSendIovecs - 1) / kSendIovecs);

    for (auto [off, len] :
         {std::pair<uint64_t, uint64_t>{0, want.size()}, {1, 1000}, {want.size() - 7, 7}, {12345, 400000}}) {
        std::vector<uint8_t> out;
        size_t writes = 0;
        httplib::DataSink sink;
        sink.write = [&](const char* d, size_t l) {
            out.insert(out.end(), d, d + l);
            ++writes;
            return true;
        };
        REQUIRE(write_recorded(sink, *body, off, len, metrics));
        CHECK(out == std::vector<uint8_t>(want.begin() + ptrdiff_t(off), want.begin() + ptrdiff_t(off + len)));
        CHECK(writes <= len / kBodyPiece + 2);   // kBodyPiece-sized writes, not one per part
    }
    httplib::DataSink refusing;
    refusing.write = [](const char*, size_t) { return false; };
    CHECK_FALSE(write_recorded(refusing, *body, 0, want.size(), metrics));
    CHECK_FALSE(write_recorded(refusing, *body, want.size(), 1, metrics));   // past the end
}

TEST_CASE("a recorded body's frames outlive their morph cache entries") {
    auto tex = test::demo_texture("flag");
    // Room for about one transition's frames: every new transition evicts the others.
    const Transition any = [&] {
        for (uint32_t f = 0; f < tex->frame_count(); ++f)
            for (const Transition& t : tex->transitions_from(f))
                if (t.steps > 1) return t;
        FAIL("the flag has no synthesized transition");
        return Transition{};
    }();
    auto small = std::make_shared<MorphCache>(MorphCache::estimate_bytes(*tex, any, false) * 2);
    const auto want = streamed(tex, std::make_shared<MorphCache>(), 31, 300, proto::FrameEncoding::Draco);
    const auto body = record(tex, small, 31, 300, proto::FrameEncoding::Draco);
    REQUIRE(body->holds.size() > 1);   // the texture and at least one transition's frames
    for (uint64_t seed = 100; seed < 140; ++seed) (void)record(tex, small, seed, 300, proto::FrameEncoding::Draco);
    CHECK(small->entries() <= 2);
    CHECK(parts_of(*body) == want);   // (under ASan, a freed part would stop it here)
}

TEST_CASE("recordings in flight stay within their budget, and give it back when they go") {
    auto tex = test::demo_texture("flag");
    auto cache = std::make_shared<MorphCache>();
    const size_t one = recording_bytes(300, kHello.size());
    auto budget = std::make_shared<RecordingBudget>(one + one / 2);   // room for one 300-frame body
    auto player = [&](uint64_t seed) { return std::make_shared<Player>(tex, cache, seed); };
    auto first = record_frames(tex, player(1), kHello, 300, proto::FrameEncoding::Draco, budget);
    REQUIRE(first);
    CHECK(budget->used() == one);
    CHECK_FALSE(record_frames(tex, player(2), kHello, 300, proto::FrameEncoding::Draco, budget));
    CHECK(budget->used() == one);   // a refused recording reserves nothing
    // A shorter one still fits beside it.
    auto small = record_frames(tex, player(3), kHello, 10, proto::FrameEncoding::Draco, budget);
    REQUIRE(small);
    CHECK(budget->used() == one + recording_bytes(10, kHello.size()));
    first.reset();
    small.reset();
    CHECK(budget->used() == 0);
    auto again = record_frames(tex, player(2), kHello, 300, proto::FrameEncoding::Draco, budget);
    REQUIRE(again);
    CHECK(parts_of(*again) == streamed(tex, cache, 2, 300, proto::FrameEncoding::Draco));
    // No room at all: never recorded (motexd then plays the body twice).
    CHECK_FALSE(
        record_frames(tex, player(4), kHello, 1, proto::FrameEncoding::Draco, std::make_shared<RecordingBudget>(0)));
}
