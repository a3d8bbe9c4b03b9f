// encoding=delta against the real motexd: key + grid deltas decode to the same animation as the
// default encoding, resume exactly from cursors, and bad requests get 400s naming `encoding`.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "core/format/draco_codec.h"
#include "core/format/grid_codec.h"
#include "core/runtime/motion_texture.h"
#include "proto/frame_decoder.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;

namespace {

struct Fixture : ServerLibrary {
    std::shared_ptr<const MotionTexture> tex;
    Fixture() : ServerLibrary("server-delta") {
        BuildParams none;
        none.grid_error = 0;
        write_bytes(lib / "plain.mtex", demo_mtex_bytes("tree", 40, none));
        tex = MotionTexture::open((lib / "flag.mtex").string());
    }
};

// Every frame's positions, decoded the way a client does.
std::vector<std::vector<float>> decode_all(const StreamResult& r, proto::FrameDecoder& dec) {
    dec.hello(r.hello());
    std::vector<std::vector<float>> out;
    for (auto* m : r.frames()) out.push_back(dec.frame(m->frame_header(), m->draco()));
    return out;
}

}   // namespace

TEST_CASE("delta: frames decode to the default encoding's animation, in a third of the bytes") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto plain = read_stream(c, "/v1/textures/flag/frames?n=400&seed=7");
    auto delta = read_stream(c, "/v1/textures/flag/frames?n=400&seed=7&encoding=delta");
    REQUIRE(plain.status == 200);
    REQUIRE(delta.status == 200);
    REQUIRE(delta.error.empty());
    const json hello = delta.hello();
    CHECK(hello["encoding"] == "delta");
    CHECK(plain.hello()["encoding"] == "draco");
    const Grid grid = Grid::from_json(hello["grid"]);
    CHECK(grid.step == fx.tex->grid().step);

    auto pf = plain.frames(), df = delta.frames();
    REQUIRE(df.size() == 400);
    for (size_t i = 0; i < df.size(); ++i) {
        auto a = pf[i]->frame_header(), b = df[i]->frame_header();
        INFO("frame " << i);
        CHECK(b.grid_key() == (i == 0));
        CHECK(b.grid_delta() == (i != 0));
        // Same frame, same metadata: only the payload encoding differs.
        CHECK(a.index == b.index);
        CHECK(a.source_frame == b.source_frame);
        CHECK(a.flags == (b.flags & ~(proto::kFlagGridKey | proto::kFlagGridDelta)));
        CHECK(a.step == b.step);
    }
    proto::FrameDecoder pd, dd;
    auto pa = decode_all(plain, pd), da = decode_all(delta, dd);
    // Each is within its own quantization of the true frame: 14-bit Draco, and the grid.
    const double diag = fx.tex->metadata()["stats"]["diagonal"].get<double>();
    double worst = 0;
    for (size_t i = 0; i < pa.size(); ++i)
        for (size_t k = 0; k < pa[i].size(); ++k) worst = std::max(worst, double(std::abs(pa[i][k] - da[i][k])));
    CHECK(worst <= grid.max_error() + diag / (1 << 13));
    CHECK(worst > 0);
    // The END cursor is the same for both encodings (cursors are about playback, not bytes).
    CHECK(plain.end()["cursor"] == delta.end()["cursor"]);
    INFO("draco " << plain.raw.size() << " bytes, delta " << delta.raw.size());
    CHECK(delta.raw.size() * 2 < plain.raw.size());
    // Deterministic: same request, same bytes.
    CHECK(read_stream(c, "/v1/textures/flag/frames?n=400&seed=7&encoding=delta").raw == delta.raw);
}

TEST_CASE("delta: a cut live stream resumed from its cursor on another motexd reconstructs exactly") {
    Fixture fx;
    Motexd d1(fx.lib), d2(fx.lib);
    auto c1 = d1.client();
    auto c2 = d2.client();
    auto whole = read_stream(c1, "/v1/textures/flag/frames?n=300&seed=5&encoding=delta");
    REQUIRE(whole.status == 200);
    proto::FrameDecoder wd;
    wd.hello(whole.hello());
    std::vector<std::vector<int32_t>> want;
    for (auto* m : whole.frames()) {
        wd.frame(m->frame_header(), m->draco());
        want.push_back(wd.grid_positions());
    }

    auto cut = read_stream(c1, "/v1/textures/flag/stream?seed=5&fps=120&encoding=delta",
                           [](const StreamResult& r) { return r.frames().size() >= 130; });
    REQUIRE(cut.status == 200);
    auto cursors = cut.of(proto::MsgType::Cursor);
    REQUIRE(!cursors.empty());
    const std::string cursor(cursors.back()->cursor_text());
    const uint64_t next = cursors.back()->cursor_next_index();
    REQUIRE(next < 130);

    // One decoder for both connections, as `motex fetch` does: frames already held are dropped.
    proto::FrameDecoder dec;
    dec.hello(cut.hello());
    std::vector<std::vector<int32_t>> got;
    for (auto* m : cut.frames()) {
        dec.frame(m->frame_header(), m->draco());
        got.push_back(dec.grid_positions());
    }
    auto rest = read_stream(
        c2, "/v1/textures/flag/frames?n=" + std::to_string(300 - next) + "&encoding=delta&cursor=" + cursor);
    REQUIRE(rest.status == 200);
    dec.hello(rest.hello());
    auto rf = rest.frames();
    REQUIRE(!rf.empty());
    CHECK(rf.front()->frame_header().grid_key());   // a resumed stream starts with a key
    for (auto* m : rf) {
        const auto h = m->frame_header();
        if (h.index < got.size()) continue;   // already have it
        dec.frame(h, m->draco());
        got.push_back(dec.grid_positions());
    }
    REQUIRE(got.size() == want.size());
    for (size_t i = 0; i < want.size(); ++i) {
        INFO("index " << i);
        REQUIRE(got[i] == want[i]);
    }
}

TEST_CASE("delta: sessions, live streams and bad requests") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto live = read_stream(c, "/v1/textures/flag/stream?seed=3&fps=120&encoding=delta",
                            [](const StreamResult& r) { return r.frames().size() >= 60; });
    REQUIRE(live.status == 200);
    proto::FrameDecoder dec;
    CHECK(decode_all(live, dec).size() == 60);

    auto created = c.Post("/v1/sessions", R"({"texture": "flag", "seed": "9"})", "application/json");
    REQUIRE(created);
    REQUIRE(created->status == 201);
    const std::string sid = json::parse(created->body)["session"];
    // Frames of the session first, then its live stream: the stream still starts with a key.
    auto sf = read_stream(c, "/v1/sessions/" + sid + "/frames?n=50&encoding=delta");
    REQUIRE(sf.status == 200);
    CHECK(sf.frames().front()->frame_header().grid_key());
    proto::FrameDecoder sd;
    CHECK(decode_all(sf, sd).size() == 50);
    auto ss = read_stream(c, "/v1/sessions/" + sid + "/stream?fps=120&encoding=delta",
                          [](const StreamResult& r) { return r.frames().size() >= 40; });
    REQUIRE(ss.status == 200);
    CHECK(ss.frames().front()->frame_header().grid_key());
    CHECK(ss.frames().front()->frame_header().index == 50);
    proto::FrameDecoder sd2;
    CHECK(decode_all(ss, sd2).size() == 40);

    check_error(c.Get("/v1/textures/flag/frames?n=10&encoding=lzma"), 400, "encoding");
    check_error(c.Get("/v1/textures/flag/frames?n=10&encoding=delta&format=pc2"), 400, "encoding");
    auto r = c.Get("/v1/textures/plain/frames?n=10&encoding=delta");
    check_error(r, 400, "encoding");
    CHECK(r->body.find("rebuild") != std::string::npos);
    check_error(c.Get("/v1/textures/plain/stream?encoding=delta"), 400, "encoding");
    // The default encoding still works for a texture without a grid, and the list says which it has.
    CHECK(read_stream(c, "/v1/textures/plain/frames?n=10").status == 200);
    auto list = json_of(c.Get("/v1/textures"));
    for (auto& t : list["textures"]) {
        if (t["id"] == "plain") CHECK(t["encodings"] == json{"draco", "weights"});
        if (t["id"] == "flag") CHECK(t["encodings"] == json{"draco", "delta", "weights"});
    }
}
