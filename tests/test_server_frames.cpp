// motexd frames?n=N, topology, textures, resume: against the real binary.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "core/format/draco_codec.h"
#include "core/runtime/motion_texture.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;

namespace {

struct Fixture : ServerLibrary {
    std::shared_ptr<const MotionTexture> tex = MotionTexture::open((lib / "flag.mtex").string());
    Fixture() : ServerLibrary("server-frames") {}
};

}   // namespace

TEST_CASE("frames: decoded Draco frames match the texture's source frames") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto r = read_stream(c, "/v1/textures/flag/frames?n=200&seed=7");
    REQUIRE(r.status == 200);
    REQUIRE(r.error.empty());
    auto hello = r.hello();
    CHECK(hello["proto"] == 1);
    CHECK(hello["texture"] == "flag");
    CHECK(hello["version"] == fx.tex->version());
    CHECK(hello["seed"] == "7");
    CHECK(hello["start_index"] == 0);
    CHECK(hello["vertices"] == fx.tex->vertex_count());
    CHECK(r.messages.front().is(proto::MsgType::Hello));
    CHECK(r.messages.back().is(proto::MsgType::End));
    auto frames = r.frames();
    REQUIRE(frames.size() == 200);

    // Quantization bound: range / 2^14 per axis; allow 2x.
    float range = 0;
    for (int a = 0; a < 3; ++a) {
        float lo = 1e30f, hi = -1e30f;
        auto pos = fx.tex->positions();
        for (size_t i = a; i < pos.size(); i += 3) lo = std::min(lo, pos[i]), hi = std::max(hi, pos[i]);
        range = std::max(range, hi - lo);
    }
    const float tol = range / float(1 << 13) + 1e-6f;

    size_t source = 0, synthesized = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
        auto h = frames[i]->frame_header();
        CHECK(h.index == i);
        auto pos = decode_positions(frames[i]->draco());
        REQUIRE(pos.size() == size_t(fx.tex->vertex_count()) * 3);
        if (h.source_frame == proto::kNone) {
            ++synthesized;
            CHECK(h.synthesized());
            CHECK(h.step >= 1);
            CHECK(h.step < h.steps);
            continue;
        }
        ++source;
        REQUIRE(h.source_frame < fx.tex->frame_count());
        const float* want = fx.tex->frame(h.source_frame);
        float worst = 0;
        for (size_t k = 0; k < pos.size(); ++k) worst = std::max(worst, std::abs(pos[k] - want[k]));
        CHECK(worst <= tol);
    }
    CHECK(source > 0);
    INFO("synthesized frames: " << synthesized);

    // CURSOR every texture-fps frames, and before END; END carries the final cursor.
    auto cursors = r.of(proto::MsgType::Cursor);
    CHECK(cursors.size() >= 200 / size_t(fx.tex->fps()));
    auto end = r.end();
    CHECK(end["reason"] == "complete");
    CHECK(end["next_index"] == 200);
    CHECK(end["cursor"] == r.headers.find("X-Motex-Cursor")->second);
    CHECK(cursors.back()->cursor_text() == end["cursor"].get<std::string>());
    CHECK(r.headers.find("X-Motex-Version")->second == fx.tex->version());
    CHECK(r.headers.count("X-Request-Id") == 1);
}

TEST_CASE("frames: the same seed gives byte-identical streams, another seed differs") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto a = read_stream(c, "/v1/textures/flag/frames?n=300&seed=42");
    auto b = read_stream(c, "/v1/textures/flag/frames?n=300&seed=42");
    auto other = read_stream(c, "/v1/textures/flag/frames?n=300&seed=43");
    REQUIRE(a.status == 200);
    REQUIRE(a.raw.size() > 1000);
    CHECK(a.raw == b.raw);
    CHECK(a.raw != other.raw);
}

TEST_CASE("frames: a cut stream resumed from a cursor equals the uncut stream, on this or another motexd") {
    Fixture fx;
    Motexd d1(fx.lib);
    Motexd d2(fx.lib);
    auto c1 = d1.client();
    auto c2 = d2.client();
    auto whole = read_stream(c1, "/v1/textures/flag/frames?n=300&seed=5");
    REQUIRE(whole.status == 200);
    auto want = frame_list(whole);
    REQUIRE(want.size() == 300);

    for (auto* c : {&c1, &c2}) {
        // Live stream, cut after 75 frames (client drops the connection).
        auto cut = read_stream(*c, "/v1/textures/flag/stream?seed=5&fps=120",
                               [](const StreamResult& r) { return r.frames().size() >= 130; });
        REQUIRE(cut.status == 200);
        auto got = frame_list(cut);
        REQUIRE(got.size() == 130);
        auto cursors = cut.of(proto::MsgType::Cursor);
        REQUIRE(!cursors.empty());
        std::string cursor(cursors.back()->cursor_text());
        uint64_t next = cursors.back()->cursor_next_index();
        CHECK(next <= 130);
        // Resume with frames?n= from the cursor; drop what we already have.
        auto rest = read_stream(*c, "/v1/textures/flag/frames?n=" + std::to_string(300 - next) + "&cursor=" + cursor);
        REQUIRE(rest.status == 200);
        CHECK(rest.hello()["start_index"] == next);
        for (auto& f : frame_list(rest))
            if (f.first >= got.size()) got.push_back(f);
        REQUIRE(got.size() == want.size());
        for (size_t i = 0; i < want.size(); ++i) {
            CHECK(got[i].first == want[i].first);
            CHECK(got[i].second == want[i].second);
        }
    }

    // The final cursor of a frames response continues it exactly.
    auto first = read_stream(c1, "/v1/textures/flag/frames?n=100&seed=5");
    std::string cur = first.headers.find("X-Motex-Cursor")->second;
    auto second = read_stream(c2, "/v1/textures/flag/frames?n=200&cursor=" + cur);
    auto joined = frame_list(first);
    for (auto& f : frame_list(second)) joined.push_back(f);
    CHECK(joined == want);
}

TEST_CASE("frames: pc2 and glb formats") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto pc2 = c.Get("/v1/textures/flag/frames?n=10&seed=1&format=pc2");
    REQUIRE(pc2);
    REQUIRE(pc2->status == 200);
    CHECK(pc2->body.substr(0, 11) == "POINTCACHE2");
    CHECK(pc2->body.size() == 32 + size_t(10) * fx.tex->vertex_count() * 12);
    CHECK(pc2->has_header("X-Motex-Cursor"));
    auto glb = c.Get("/v1/textures/flag/frames?n=10&seed=1&format=glb");
    REQUIRE(glb);
    REQUIRE(glb->status == 200);
    CHECK(glb->body.substr(0, 4) == "glTF");
    // Same frames as the stream format.
    auto s = c.Get("/v1/textures/flag/frames?n=10&seed=1");
    CHECK(s->get_header_value("X-Motex-Cursor") == pc2->get_header_value("X-Motex-Cursor"));
    check_error(c.Get("/v1/textures/flag/frames?n=10&format=obj"), 400, "format");
}

TEST_CASE("textures: list, detail, topology, heatmap, metrics, health") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto list = json_of(c.Get("/v1/textures"));
    REQUIRE(list["textures"].size() == 1);
    auto t = list["textures"][0];
    CHECK(t["id"] == "flag");
    CHECK(t["frames"] == fx.tex->frame_count());
    CHECK(t["vertices"] == fx.tex->vertex_count());
    CHECK(t["version"] == fx.tex->version());
    CHECK(t["transitions"] == fx.tex->transitions().size());
    CHECK(t["bytes"] == fx.tex->size_bytes());

    auto detail = json_of(c.Get("/v1/textures/flag"));
    CHECK(detail["metadata"].is_object());
    CHECK(detail["heatmap"] == "/v1/textures/flag/heatmap.png");
    REQUIRE(detail["transitions"].size() == fx.tex->transitions().size());
    if (!detail["transitions"].empty()) {
        auto tr = detail["transitions"][0];
        for (const char* k : {"from", "landing", "steps", "kind", "cost"}) CHECK(tr.contains(k));
    }

    auto topo = c.Get("/v1/textures/flag/topology");
    REQUIRE(topo);
    REQUIRE(topo->status == 200);
    CHECK(topo->get_header_value("Content-Type") == "application/octet-stream");
    CHECK(topo->get_header_value("X-Motex-Version") == fx.tex->version());
    auto want = fx.tex->encoded_topology();
    CHECK(topo->body == std::string(reinterpret_cast<const char*>(want.data()), want.size()));
    auto mesh =
        decode_mesh(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(topo->body.data()), topo->body.size()));
    CHECK(mesh.triangles.size() == fx.tex->triangles().size());

    auto png = c.Get("/v1/textures/flag/heatmap.png");
    REQUIRE(png);
    REQUIRE(png->status == 200);
    CHECK(png->body.substr(1, 3) == "PNG");
    auto png2 = c.Get("/v1/textures/flag/heatmap.png");
    CHECK(png2->body == png->body);

    CHECK(c.Get("/healthz")->status == 200);
    CHECK(c.Get("/readyz")->status == 200);
    read_stream(c, "/v1/textures/flag/frames?n=50&seed=1");
    CHECK(d.metric_reaching("motexd_frames_sent_total", 50) >= 50);
    CHECK(d.metric_reaching("motexd_sent_bytes_total", 1) > 0);
    CHECK(d.metric("motexd_textures") == 1);
    CHECK(d.metric_when("motexd_streams_active", [](double v) { return v == 0; }) == 0);
    CHECK(d.metric("motexd_morph_cache_hits_total") >= 0);
    CHECK(d.metric("motexd_morph_cache_misses_total") >= 0);
    CHECK(d.metric("motexd_morph_cache_bytes") >= 0);
    CHECK(d.metric("motexd_jobs{state=\"done\"}") == 0);
    CHECK(d.metric("motexd_requests_total{code=\"200\"}") > 0);
    CHECK(d.metric("motexd_sessions") == 0);

    auto root = c.Get("/");
    REQUIRE(root);
    CHECK(root->status == 200);
    CHECK(d.log().find("GET /v1/textures ") != std::string::npos);
}

TEST_CASE("frames: Range requests get exactly the bytes asked for, computed or cached") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    const std::string url = "/v1/textures/flag/frames?n=40&seed=11";
    auto whole = c.Get(url);
    REQUIRE(whole);
    REQUIRE(whole->status == 200);
    const std::string& body = whole->body;
    REQUIRE(body.size() > 5000);
    // Again and again: the second request fills the response cache, the third is served from it.
    for (int round = 0; round < 3; ++round) {
        INFO("round " << round);
        auto part = c.Get(url, {{"Range", "bytes=1000-2999"}});
        REQUIRE(part);
        CHECK(part->status == 206);
        CHECK(part->body == body.substr(1000, 2000));
        auto tail = c.Get(url, {{"Range", "bytes=-77"}});
        REQUIRE(tail);
        CHECK(tail->status == 206);
        CHECK(tail->body == body.substr(body.size() - 77));
        auto again = c.Get(url);
        REQUIRE(again);
        CHECK(again->body == body);
    }
}
