// proto/stream.h: the stream format encoder and incremental decoder.
#include <catch2/catch.hpp>

#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "proto/stream.h"
#include "proto/weights.h"

using namespace motex::proto;

namespace {

std::string sample_stream() {
    std::string s;
    append_preamble(s);
    append_hello(s, R"({"proto":1,"texture":"flag"})");
    FrameHeader h;
    h.index = 7;
    h.source_frame = 3;
    h.flags = kFlagTransitionStart;
    h.transition_from = 2;
    h.transition_landing = 9;
    h.step = 1;
    h.steps = 4;
    std::vector<uint8_t> draco = {1, 2, 3, 4, 5};
    append_frame(s, h, draco);
    append_cursor(s, 8, "abcDEF_-");
    append_end(s, end_json("complete", "abcDEF_-", 8));
    return s;
}

void check_sample(const std::vector<Message>& m) {
    REQUIRE(m.size() == 4);
    CHECK(m[0].is(MsgType::Hello));
    CHECK(m[0].text() == R"({"proto":1,"texture":"flag"})");
    REQUIRE(m[1].is(MsgType::Frame));
    FrameHeader h = m[1].frame_header();
    CHECK(h.index == 7);
    CHECK(h.source_frame == 3);
    CHECK(h.flags == kFlagTransitionStart);
    CHECK(h.transition_from == 2);
    CHECK(h.transition_landing == 9);
    CHECK(h.step == 1);
    CHECK(h.steps == 4);
    CHECK(std::vector<uint8_t>(m[1].draco().begin(), m[1].draco().end()) == std::vector<uint8_t>{1, 2, 3, 4, 5});
    REQUIRE(m[2].is(MsgType::Cursor));
    CHECK(m[2].cursor_next_index() == 8);
    CHECK(m[2].cursor_text() == "abcDEF_-");
    REQUIRE(m[3].is(MsgType::End));
    CHECK(m[3].text() == R"({"reason":"complete","cursor":"abcDEF_-","next_index":8})");
}

}   // namespace

TEST_CASE("preamble and header layout are exactly as STREAM.md says") {
    std::string s;
    append_preamble(s);
    REQUIRE(s.size() == 8);
    CHECK(s.substr(0, 4) == "MTXS");
    CHECK(uint8_t(s[4]) == 1);
    CHECK(uint8_t(s[5]) == 0);
    CHECK(s[6] == 0);
    CHECK(s[7] == 0);
    std::vector<uint8_t> v;
    append_header(v, MsgType::Cursor, 0x01020304);
    REQUIRE(v.size() == 8);
    CHECK(v == std::vector<uint8_t>{4, 3, 2, 1, 3, 0, 0, 0});
}

TEST_CASE("frame header is 28 little-endian bytes") {
    FrameHeader h{0x0102030405060708ull, 0x11121314u, 0x7u, 0x21222324u, 0x31323334u, 0x4142, 0x5152};
    uint8_t b[kFrameHeaderSize];
    h.write(b);
    CHECK(b[0] == 0x08);
    CHECK(b[7] == 0x01);
    CHECK(b[8] == 0x14);
    CHECK(b[12] == 0x07);
    CHECK(b[16] == 0x24);
    CHECK(b[20] == 0x34);
    CHECK(b[24] == 0x42);
    CHECK(b[26] == 0x52);
    CHECK(FrameHeader::read(b) == h);

    uint8_t prefix[kFramePrefixSize];
    write_frame_prefix(prefix, h, 100);
    CHECK(le::get32(prefix) == 128);
    CHECK(le::get16(prefix + 4) == 2);
    CHECK(FrameHeader::read(prefix + 8) == h);
}

TEST_CASE("round trip through a whole buffer") { check_sample(decode_all(sample_stream())); }

TEST_CASE("incremental decode with 1-byte pieces") {
    std::string s = sample_stream();
    StreamDecoder d;
    std::vector<Message> got;
    for (char c : s) {
        d.feed(&c, 1);
        while (auto m = d.next()) got.push_back(std::move(*m));
    }
    CHECK(d.buffered() == 0);
    check_sample(got);
}

TEST_CASE("incremental decode with random pieces") {
    std::string s;
    append_preamble(s);
    std::vector<uint8_t> big(100000);
    for (size_t i = 0; i < big.size(); ++i) big[i] = uint8_t(i * 7);
    for (int i = 0; i < 20; ++i) {
        FrameHeader h;
        h.index = uint64_t(i);
        append_frame(s, h, std::span<const uint8_t>(big).first(size_t(i) * 5000));
    }
    std::mt19937 rng(1);
    StreamDecoder d;
    std::vector<Message> got;
    size_t pos = 0;
    while (pos < s.size()) {
        size_t n = std::min<size_t>(s.size() - pos, rng() % 4096 + 1);
        d.feed(s.data() + pos, n);
        pos += n;
        while (auto m = d.next()) got.push_back(std::move(*m));
    }
    REQUIRE(got.size() == 20);
    for (int i = 0; i < 20; ++i) {
        CHECK(got[size_t(i)].frame_header().index == uint64_t(i));
        CHECK(got[size_t(i)].draco().size() == size_t(i) * 5000);
        CHECK(std::equal(got[size_t(i)].draco().begin(), got[size_t(i)].draco().end(), big.begin()));
    }
}

TEST_CASE("unknown message types are skipped") {
    std::string s;
    append_preamble(s);
    std::vector<uint8_t> junk = {9, 9, 9};
    append_message(s, 77, junk);
    append_message(s, 0, {});
    append_cursor(s, 5, "x");
    StreamDecoder d;
    d.feed(s);
    auto m = d.next();
    REQUIRE(m);
    CHECK(m->is(MsgType::Cursor));
    CHECK(d.skipped() == 2);
    CHECK(!d.next());

    StreamDecoder raw;
    raw.skip_unknown(false);
    raw.feed(s);
    auto u = raw.next();
    REQUIRE(u);
    CHECK(u->type == 77);
}

TEST_CASE("bad magic, version and oversize are rejected") {
    SECTION("bad magic, detected from the first byte") {
        StreamDecoder d;
        d.feed("X", 1);
        CHECK_THROWS_AS(d.next(), StreamError);
        CHECK(d.failed());
        CHECK_THROWS_AS(d.next(), StreamError);
    }
    SECTION("HTTP error body instead of a stream") {
        StreamDecoder d;
        d.feed(std::string_view(R"({"error":{}})"));
        CHECK_THROWS_AS(d.next(), StreamError);
    }
    SECTION("unknown version") {
        std::string s;
        append_preamble(s);
        s[4] = 2;
        StreamDecoder d;
        d.feed(s);
        CHECK_THROWS_WITH(d.next(), Catch::Contains("version 2"));
    }
    SECTION("oversized payload, rejected from the header alone") {
        std::string s;
        append_preamble(s);
        append_header(s, MsgType::Frame, kMaxPayload + 1);
        StreamDecoder d;
        d.feed(s);
        CHECK_THROWS_WITH(d.next(), Catch::Contains("over the limit"));
    }
    SECTION("custom limit") {
        std::string s;
        append_preamble(s);
        append_hello(s, std::string(2000, ' '));
        StreamDecoder d(1000);
        d.feed(s);
        CHECK_THROWS_AS(d.next(), StreamError);
    }
    SECTION("short FRAME and CURSOR payloads") {
        std::string s;
        append_preamble(s);
        append_message(s, uint16_t(MsgType::Frame), std::vector<uint8_t>(10));
        StreamDecoder d;
        d.feed(s);
        CHECK_THROWS_AS(d.next(), StreamError);
        std::string c;
        append_preamble(c);
        append_message(c, uint16_t(MsgType::Cursor), std::vector<uint8_t>(3));
        StreamDecoder d2;
        d2.feed(c);
        CHECK_THROWS_AS(d2.next(), StreamError);
    }
    SECTION("truncated stream") {
        std::string s = sample_stream();
        s.pop_back();
        CHECK_THROWS_AS(decode_all(s), StreamError);
    }
}

TEST_CASE("json helpers escape") {
    CHECK(error_json("bad", "a\"b\\c\n") == R"({"error":{"code":"bad","message":"a\"b\\c\n"}})");
}

// ---- HELLO (proto/hello.h) ------------------------------------------------------------------

#include <nlohmann/json.hpp>

#include "proto/frame_decoder.h"
#include "proto/hello.h"

TEST_CASE("HELLO round trip: to_json and from_json agree field by field", "[proto][hello]") {
    Hello h;
    h.texture = "horse-gallop";
    h.version = "0123456789abcdef";
    h.frames = 24;
    h.vertices = 8431;
    h.texture_fps = 29.97f;   // a float on the server (MotionTexture::fps)
    h.fps = 40;
    h.seed = 18446744073709551615ull;   // beyond a JS number: a string on the wire
    h.start_index = 250;
    h.session = "s-00ff";
    h.count = 120;
    h.encoding = kEncodingDelta;
    motex::Grid g;
    g.origin[0] = -1.5f;
    g.step = 1e-3;
    h.grid = g;

    const nlohmann::json j = h.to_json();
    CHECK(j["seed"] == "18446744073709551615");
    CHECK(j["proto"] == kVersion);
    const Hello back = Hello::from_json(nlohmann::json::parse(h.dump()));
    CHECK(back.texture == h.texture);
    CHECK(back.version == h.version);
    CHECK(back.frames == h.frames);
    CHECK(back.vertices == h.vertices);
    CHECK(back.texture_fps == h.texture_fps);
    CHECK(back.fps == h.fps);
    CHECK(back.seed == h.seed);
    CHECK(back.start_index == h.start_index);
    CHECK(back.session == h.session);
    CHECK(back.count == h.count);
    CHECK(back.encoding == h.encoding);
    REQUIRE(back.grid);
    CHECK(back.grid->origin[0] == g.origin[0]);
    CHECK(back.grid->step == g.step);
    CHECK(back.dump() == h.dump());
}

TEST_CASE("HELLO bytes are those of the hand-built object it replaced", "[proto][hello]") {
    // What the server built by hand for frames?n=N before proto/hello.h.
    const float tex_fps = 29.97f;
    const nlohmann::json old = {{"proto", kVersion},
                                {"texture", "flag"},
                                {"version", "v1"},
                                {"frames", 48u},
                                {"vertices", 561u},
                                {"texture_fps", tex_fps},
                                {"fps", tex_fps},
                                {"seed", std::to_string(42ull)},
                                {"start_index", uint64_t(7)},
                                {"count", int64_t(10)},
                                {"encoding", kEncodingDraco}};
    Hello h;
    h.texture = "flag";
    h.version = "v1";
    h.frames = 48;
    h.vertices = 561;
    h.texture_fps = tex_fps;
    h.fps = tex_fps;
    h.seed = 42;
    h.start_index = 7;
    h.count = 10;
    CHECK(h.dump() == old.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    CHECK(h.dump().find("\"session\"") == std::string::npos);
    CHECK(h.dump().find("\"grid\"") == std::string::npos);
}

TEST_CASE("HELLO: unknown fields are ignored, missing ones keep defaults", "[proto][hello]") {
    const auto j = nlohmann::json::parse(
        R"({"proto":1,"texture":"flag","vertices":12,"seed":"5","future_field":{"x":[1,2]},"another":true})");
    const Hello h = Hello::from_json(j);
    CHECK(h.texture == "flag");
    CHECK(h.vertices == 12);
    CHECK(h.seed == 5);
    CHECK(h.encoding == kEncodingDraco);
    CHECK_FALSE(h.session);
    CHECK_FALSE(h.count);
    CHECK_FALSE(h.grid);
    CHECK(h.start_index == 0);
}

TEST_CASE("HELLO: wrong types and a delta HELLO without its grid are StreamErrors", "[proto][hello]") {
    CHECK_THROWS_AS(Hello::from_json(nlohmann::json::array()), StreamError);
    CHECK_THROWS_AS(Hello::from_json(nlohmann::json::parse(R"({"vertices":"many"})")), StreamError);
    CHECK_THROWS_AS(Hello::from_json(nlohmann::json::parse(R"({"seed":"not a number"})")), StreamError);
    CHECK_THROWS_WITH(Hello::from_json(nlohmann::json::parse(R"({"encoding":"delta"})")), Catch::Contains("grid"));
    // Integer fields take integers in range only: a float out of an unsigned's range was undefined
    // behaviour in the conversion (fuzz_stream, fuzz/regressions/stream/hello-frames-2e19).
    for (const char* bad : {R"({"frames":2.00071e19})", R"({"frames":-1})", R"({"frames":1.5})",
                            R"({"frames":4294967296})", R"({"vertices":1e300})", R"({"batch":-7})", R"({"proto":"1"})",
                            R"({"start_index":-1})", R"({"start_index":1.8e19})"})
        CHECK_THROWS_WITH(Hello::from_json(nlohmann::json::parse(bad)), Catch::Contains("unsigned"));
    CHECK(Hello::from_json(nlohmann::json::parse(R"({"frames":4294967295})")).frames == 4294967295u);
    CHECK(Hello::from_json(nlohmann::json::parse(R"({"start_index":18446744073709551615})")).start_index == UINT64_MAX);
    CHECK_THROWS_WITH(Hello::from_json(nlohmann::json::parse(
                          R"({"encoding":"weights","basis":{"url":"u","version":"v","frames":-2}})")),
                      Catch::Contains("basis"));
    FrameDecoder dec;
    CHECK_THROWS_WITH(dec.hello(nlohmann::json::parse(R"({"encoding":"zstd"})")), Catch::Contains("unknown encoding"));
}

// ---- encoding=weights (issue 12) ----------------------------------------------------------

TEST_CASE("weights FRAME: count, reserved bytes and terms little-endian, as STREAM.md says", "[proto][weights]") {
    motex::FrameTerms t;
    t.count = 3;
    t.term[0] = {2, -0.5f};
    t.term[1] = {3, 1.25f};
    t.term[2] = {70000, 0.25f};
    FrameHeader h;
    h.index = 9;
    h.source_frame = kNone;
    h.flags = kFlagSynthesized;
    std::string s;
    append_weights_frame(s, h, t);
    REQUIRE(s.size() == kFramePrefixSize + 4 + 3 * 8);
    const auto* p = reinterpret_cast<const uint8_t*>(s.data());
    CHECK(le::get32(p) == kFrameHeaderSize + 28);   // message length
    const FrameHeader back = FrameHeader::read(p + kHeaderSize);
    CHECK(back.flags == (kFlagSynthesized | kFlagWeights));
    CHECK(back.weights());
    CHECK(kFlagWeights == 32u);
    const uint8_t* w = p + kFramePrefixSize;
    CHECK(w[0] == 3);
    CHECK((w[1] | w[2] | w[3]) == 0);
    CHECK(le::get32(w + 4 + 16) == 70000u);
    const uint32_t bits = le::get32(w + 4 + 8 + 4);   // term 1's weight
    float f;
    std::memcpy(&f, &bits, 4);
    CHECK(f == 1.25f);
    CHECK(parse_weights({w, 28}) == t);
    CHECK(kMaxWeightsPayload == 36);
}

TEST_CASE("weights FRAME: a bad payload is a StreamError", "[proto][weights]") {
    uint8_t buf[40] = {};
    CHECK_THROWS_WITH(parse_weights({buf, 3}), Catch::Contains("shorter than 4"));
    CHECK_THROWS_WITH(parse_weights({buf, 12}), Catch::Contains("0 terms"));
    buf[0] = 5;
    CHECK_THROWS_WITH(parse_weights({buf, 40}), Catch::Contains("5 terms"));
    buf[0] = 2;
    CHECK_THROWS_WITH(parse_weights({buf, 12}), Catch::Contains("12 bytes for 2 terms"));
    const float inf = std::numeric_limits<float>::infinity();
    std::memcpy(buf + 8, &inf, 4);
    CHECK_THROWS_WITH(parse_weights({buf, 20}), Catch::Contains("non-finite"));
    motex::FrameTerms none;
    std::string s;
    CHECK_THROWS_AS(append_weights_frame(s, FrameHeader{}, none), StreamError);
}

TEST_CASE("HELLO basis: a weights HELLO names its basis, a basis stream says basis: true", "[proto][hello][weights]") {
    Hello h;
    h.texture = "flag";
    h.version = "v9";
    h.frames = 3;
    h.vertices = 2;
    h.encoding = kEncodingWeights;
    h.basis = BasisRef{"/v1/textures/flag/basis?version=v9", "v9", 3};
    const auto j = nlohmann::json::parse(h.dump());
    CHECK(j["basis"]["url"] == "/v1/textures/flag/basis?version=v9");
    CHECK(j["basis"]["frames"] == 3);
    const Hello back = Hello::from_json(j);
    REQUIRE(back.basis);
    CHECK(*back.basis == *h.basis);
    CHECK(back.weights());
    CHECK_THROWS_WITH(Hello::from_json(nlohmann::json::parse(R"({"encoding":"weights"})")), Catch::Contains("basis"));
    CHECK_THROWS_WITH(Hello::from_json(nlohmann::json::parse(R"({"encoding":"weights","basis":true})")),
                      Catch::Contains("basis"));
    const Hello b = Hello::from_json(nlohmann::json::parse(R"({"basis":true,"precision":"exact","count":3})"));
    CHECK(b.basis_stream);
    CHECK(b.precision == "exact");
    CHECK_FALSE(b.basis);
    // A draco HELLO carries neither.
    CHECK(Hello{}.dump().find("basis") == std::string::npos);
}

TEST_CASE("FrameDecoder: weights frames are the weighted sum of the basis frames", "[proto][weights]") {
    auto basis = std::make_shared<Basis>();
    basis->version = "v9";
    basis->frames = 3;
    basis->vertices = 2;
    basis->positions = {0, 0, 0, 1, 1, 1, /**/ 2, 0, 0, 3, 1, 1, /**/ 4, 4, 4, 5, 5, 5};
    Hello h;
    h.vertices = 2;
    h.encoding = kEncodingWeights;
    h.basis = BasisRef{"/b", "v9", 3};
    FrameDecoder dec;
    CHECK(dec.needs_basis(h));
    CHECK_THROWS_WITH(dec.hello(h), Catch::Contains("no basis for version v9"));
    dec.set_basis(basis);
    CHECK_FALSE(dec.needs_basis(h));
    dec.hello(h);
    motex::FrameTerms t;
    t.count = 2;
    t.term[0] = {0, 0.25f};
    t.term[1] = {2, 0.75f};
    uint8_t payload[kMaxWeightsPayload];
    const size_t n = write_weights_payload(payload, t);
    FrameHeader fh;
    fh.flags = kFlagWeights;
    const std::vector<float> want = {3, 3, 3, 0.25f * 1 + 0.75f * 5, 0.25f * 1 + 0.75f * 5, 0.25f * 1 + 0.75f * 5};
    CHECK(dec.frame(fh, {payload, n}) == want);
    // A term past the basis, a positions frame in a weights stream, a weights frame elsewhere.
    t.term[1].frame = 3;
    write_weights_payload(payload, t);
    CHECK_THROWS_WITH(dec.frame(fh, {payload, n}), Catch::Contains("source frame 3 of 3"));
    CHECK_THROWS_WITH(dec.frame(FrameHeader{}, {payload, n}), Catch::Contains("positions frame"));
    FrameDecoder plain;
    plain.hello(Hello{});
    CHECK_THROWS_WITH(plain.frame(fh, {payload, n}), Catch::Contains("not encoding=weights"));
    // Another version's HELLO needs its own basis.
    h.basis->version = "v10";
    CHECK(dec.needs_basis(h));
}

TEST_CASE("BasisReader: a HELLO larger than the reader's limit is refused before allocating", "[proto][weights]") {
    const auto hello = [](uint32_t frames, uint32_t vertices) {
        return Hello::from_json(nlohmann::json::parse(R"({"basis":true,"frames":)" + std::to_string(frames) +
                                                      R"(,"vertices":)" + std::to_string(vertices) + "}"));
    };
    // 2^31 floats (8 GiB) from a 40-byte HELLO: over the default limit.
    CHECK_THROWS_WITH(BasisReader{}.hello(hello(1u << 16, 1u << 15)), Catch::Contains("limit of 268435456 floats"));
    // A caller's own limit, both sides of it.
    BasisReader small(3 * 10 * 100);
    CHECK_NOTHROW(small.hello(hello(10, 100)));
    CHECK_THROWS_AS(small.hello(hello(10, 101)), StreamError);
}
