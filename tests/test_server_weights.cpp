// encoding=weights and GET .../basis against the real motexd (issue 12): every FRAME carries its
// terms, and the terms weighed on the exact basis are the frames motexd's other outputs carry
// (frames?format=pc2 within 1e-6 of the diagonal, the draco stream within its quantization),
// for graph, on-demand and resumed streams; the basis is an immutable, cacheable, ranged stream.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/format/draco_codec.h"
#include "core/io/load_animation.h"
#include "core/io/pc2.h"
#include "core/runtime/motion_texture.h"
#include "proto/frame_decoder.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;

namespace {

const std::string kToken = "weights-token";

struct Fixture : ServerLibrary {
    std::shared_ptr<const MotionTexture> flag = MotionTexture::open((lib / "flag.mtex").string());
    double diag = flag->metadata()["stats"]["diagonal"].get<double>();
    Fixture() : ServerLibrary("server-weights", kToken) {}
    std::vector<std::string> args() const { return auth(); }
};

// The basis of a HELLO, read as a client does (proto::BasisReader).
std::shared_ptr<const proto::Basis> read_basis(httplib::Client& c, const std::string& path) {
    auto r = read_stream(c, path);
    INFO(path << " " << r.raw.substr(0, 300));
    REQUIRE(r.status == 200);
    REQUIRE(r.error.empty());
    proto::BasisReader reader;
    for (auto& m : r.messages) {
        if (m.is(proto::MsgType::Hello)) reader.hello(proto::Hello::from_json(json::parse(m.text())));
        if (m.is(proto::MsgType::Frame)) reader.frame(m.frame_header(), m.draco());
    }
    CHECK(r.end()["reason"] == "complete");
    return std::make_shared<const proto::Basis>(reader.take());
}

// Positions of every frame of a weights stream, decoded with the exact basis its HELLO names.
std::vector<std::vector<float>> decode_weights(httplib::Client& c, const StreamResult& r, proto::FrameDecoder& dec) {
    const proto::Hello h = proto::Hello::from_json(r.hello());
    REQUIRE(h.weights());
    REQUIRE(h.basis);
    if (dec.needs_basis(h)) dec.set_basis(read_basis(c, h.basis->url + "&precision=exact"));
    dec.hello(h);
    std::vector<std::vector<float>> out;
    for (auto* m : r.frames()) {
        const auto fh = m->frame_header();
        REQUIRE(fh.weights());
        REQUIRE(m->draco().size() <= proto::kMaxWeightsPayload);
        out.push_back(dec.frame(fh, m->draco()));
        // The terms as the spec has them: 1..4, distinct ascending frames, weights summing to 1.
        const FrameTerms& t = dec.terms();
        REQUIRE(t.count >= 1);
        double sum = 0;
        for (int i = 0; i < t.count; ++i) {
            sum += t.term[i].weight;
            if (i) CHECK(t.term[i - 1].frame < t.term[i].frame);
        }
        CHECK(std::abs(sum - 1) < 1e-5);
        if (fh.source_frame != proto::kNone) {
            CHECK(t.count == 1);
            CHECK(t.term[0].frame == fh.source_frame);
        }
    }
    return out;
}

// frames?format=pc2 of the same request: the player's own float positions.
std::vector<std::vector<float>> pc2_frames(httplib::Client& c, const std::string& path, uint32_t vertices) {
    auto r = c.Get(path);
    REQUIRE(r);
    INFO(r->body.substr(0, 300));
    REQUIRE(r->status == 200);
    const size_t per = size_t(vertices) * 3;
    REQUIRE(r->body.size() >= 32);
    REQUIRE((r->body.size() - 32) % (per * 4) == 0);
    std::vector<std::vector<float>> out((r->body.size() - 32) / (per * 4), std::vector<float>(per));
    for (size_t i = 0; i < out.size(); ++i) std::memcpy(out[i].data(), r->body.data() + 32 + i * per * 4, per * 4);
    return out;
}

double max_diff(const std::vector<std::vector<float>>& a, const std::vector<std::vector<float>>& b) {
    REQUIRE(a.size() == b.size());
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        REQUIRE(a[i].size() == b[i].size());
        for (size_t k = 0; k < a[i].size(); ++k) worst = std::max(worst, std::fabs(double(a[i][k]) - b[i][k]));
    }
    return worst;
}

}   // namespace

TEST_CASE("weights: frames weighed on the exact basis are the pc2 frames, and the draco stream within quantization") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    const int n = 600;
    auto w = read_stream(c, "/v1/textures/flag/frames?n=" + std::to_string(n) + "&seed=7&encoding=weights");
    auto plain = read_stream(c, "/v1/textures/flag/frames?n=" + std::to_string(n) + "&seed=7");
    REQUIRE(w.status == 200);
    REQUIRE(w.error.empty());
    const json hello = w.hello();
    CHECK(hello["encoding"] == "weights");
    CHECK(hello["basis"]["url"] == "/v1/textures/flag/basis?version=" + fx.flag->version());
    CHECK(hello["basis"]["version"] == fx.flag->version());
    CHECK(hello["basis"]["frames"] == fx.flag->frame_count());

    auto wf = w.frames(), pf = plain.frames();
    REQUIRE(wf.size() == size_t(n));
    size_t multi = 0;
    for (size_t i = 0; i < wf.size(); ++i) {
        auto a = pf[i]->frame_header(), b = wf[i]->frame_header();
        INFO("frame " << i);
        CHECK(a.index == b.index);
        CHECK(a.source_frame == b.source_frame);
        CHECK((a.flags | proto::kFlagWeights) == b.flags);
        CHECK(a.transition_from == b.transition_from);
        CHECK(a.step == b.step);
        if (proto::parse_weights(wf[i]->draco()).count > 1) ++multi;
    }
    CHECK(multi > 0);   // the walk went through synthesized frames

    proto::FrameDecoder wd;
    auto weighed = decode_weights(c, w, wd);
    auto exact = pc2_frames(c, "/v1/textures/flag/frames?n=" + std::to_string(n) + "&seed=7&format=pc2",
                            fx.flag->vertex_count());
    const double e_exact = max_diff(weighed, exact);
    INFO("weights vs pc2: " << e_exact / fx.diag << " of the diagonal");
    CHECK(e_exact <= 1e-6 * fx.diag);

    proto::FrameDecoder pd;
    pd.hello(plain.hello());
    std::vector<std::vector<float>> drawn;
    for (auto* m : pf) drawn.push_back(pd.frame(m->frame_header(), m->draco()));
    CHECK(max_diff(weighed, drawn) <= fx.diag / (1 << 13));
    CHECK(plain.end()["cursor"] == w.end()["cursor"]);
    INFO("draco " << plain.raw.size() << " bytes, weights " << w.raw.size());
    CHECK(w.raw.size() * 20 < plain.raw.size());
    // Deterministic: same request, same bytes.
    CHECK(read_stream(c, "/v1/textures/flag/frames?n=" + std::to_string(n) + "&seed=7&encoding=weights").raw == w.raw);
}

TEST_CASE("weights: the shared clips weigh to their pc2 frames within 1e-6 of the diagonal, long splines included") {
    TempDir dir("server-weights-shared");
    const fs::path lib = dir / "lib";
    fs::create_directories(lib);
    std::vector<std::string> ids;
    for (const char* name : {"pdance", "horse-gallop"}) {
        auto src = shared_data(name);
        if (!src) continue;
        write_bytes(lib / (std::string(name) + ".mtex"), shared_mtex_bytes(*src));
        ids.push_back(name);
    }
    if (ids.empty()) skip_missing(::motex::test::shared_data_root() / "pdance");
    Motexd d(lib);
    auto c = d.client();
    for (const std::string& id : ids) {
        INFO(id);
        auto tex = MotionTexture::open((lib / (id + ".mtex")).string());
        const double diag = tex->metadata()["stats"]["diagonal"].get<double>();
        const std::string q = "/v1/textures/" + id + "/frames?n=400&seed=2";
        auto w = read_stream(c, q + "&encoding=weights");
        REQUIRE(w.status == 200);
        proto::FrameDecoder dec;
        auto weighed = decode_weights(c, w, dec);
        float largest = 0;
        for (auto* m : w.frames())
            for (const auto& t : proto::parse_weights(m->draco())) largest = std::max(largest, std::fabs(t.weight));
        INFO("largest |weight| " << largest);
        const double e = max_diff(weighed, pc2_frames(c, q + "&format=pc2", tex->vertex_count()));
        INFO("weights vs pc2: " << e / diag << " of the diagonal");
        CHECK(e <= 1e-6 * diag);
    }
}

TEST_CASE("weights: live and session streams with on-demand transitions, resumed from a cursor in another encoding") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    const uint32_t V = fx.flag->vertex_count();

    // A live stream of a seed is the frames of that seed.
    auto live = read_stream(c, "/v1/textures/flag/stream?seed=3&fps=120&encoding=weights",
                            [](const StreamResult& r) { return r.frames().size() >= 150; });
    REQUIRE(live.status == 200);
    proto::FrameDecoder dec;
    auto got = decode_weights(c, live, dec);
    got.resize(150);
    CHECK(max_diff(got, pc2_frames(c, "/v1/textures/flag/frames?n=150&seed=3&format=pc2", V)) <= 1e-6 * fx.diag);

    // A session asked for on-demand transitions before and while streaming.
    auto created = c.Post("/v1/sessions", R"({"texture": "flag", "seed": "9"})", "application/json");
    REQUIRE(created);
    REQUIRE(created->status == 201);
    const std::string sid = json::parse(created->body)["session"];
    REQUIRE(c.Post("/v1/sessions/" + sid + "/transition", R"({"to": 40})", "application/json")->status == 202);
    auto ss = read_stream(c, "/v1/sessions/" + sid + "/stream?fps=120&encoding=weights",
                          [](const StreamResult& r) { return r.frames().size() >= 200; });
    REQUIRE(ss.status == 200);
    const std::string start = ss.headers.find("X-Motex-Cursor")->second;
    size_t on_demand = 0;
    for (auto* m : ss.frames()) on_demand += m->frame_header().on_demand() ? 1 : 0;
    CHECK(on_demand > 0);
    proto::FrameDecoder sd;
    auto sess = decode_weights(c, ss, sd);
    sess.resize(200);
    // The start cursor holds the pending target: its pc2 replays the same frames.
    CHECK(max_diff(sess, pc2_frames(c, "/v1/textures/flag/frames?n=200&format=pc2&cursor=" + start, V)) <=
          1e-6 * fx.diag);

    // Cut a weights stream, resume it as draco from its last cursor (and back as weights):
    // cursors do not depend on the encoding.
    auto cut = read_stream(c, "/v1/textures/flag/stream?seed=5&fps=120&encoding=weights",
                           [](const StreamResult& r) { return r.frames().size() >= 130; });
    auto cursors = cut.of(proto::MsgType::Cursor);
    REQUIRE(!cursors.empty());
    const std::string cursor(cursors.back()->cursor_text());
    const uint64_t next = cursors.back()->cursor_next_index();
    auto rest_d = read_stream(c, "/v1/textures/flag/frames?n=100&cursor=" + cursor);
    auto rest_w = read_stream(c, "/v1/textures/flag/frames?n=100&encoding=weights&cursor=" + cursor);
    REQUIRE(rest_d.status == 200);
    REQUIRE(rest_w.status == 200);
    REQUIRE(rest_w.frames().front()->frame_header().index == next);
    auto whole = pc2_frames(c, "/v1/textures/flag/frames?n=" + std::to_string(next + 100) + "&seed=5&format=pc2", V);
    proto::FrameDecoder rd;
    auto resumed = decode_weights(c, rest_w, rd);
    std::vector<std::vector<float>> tail(whole.begin() + std::ptrdiff_t(next), whole.end());
    CHECK(max_diff(resumed, tail) <= 1e-6 * fx.diag);
    for (size_t i = 0; i < 100; ++i)
        CHECK(rest_d.frames()[i]->frame_header().source_frame == rest_w.frames()[i]->frame_header().source_frame);
}

TEST_CASE("weights: the basis resource: exact and stored frames, ETag, Cache-Control, 304, Range, 404") {
    Fixture fx;
    Motexd d(fx.lib, fx.args());
    auto c = d.client();
    const std::string V = fx.flag->version();
    const std::string path = "/v1/textures/flag/basis";

    CHECK(json_of(c.Get("/v1/textures/flag"))["basis"] == path + "?version=" + V);
    auto stored = read_stream(c, path);
    REQUIRE(stored.status == 200);
    const json h = stored.hello();
    CHECK(h["basis"] == true);
    CHECK(h["count"] == fx.flag->frame_count());
    CHECK(h["encoding"] == "draco");
    CHECK(h["precision"] == "stored");
    CHECK(stored.headers.find("ETag")->second == "\"" + V + "\"");
    CHECK(stored.headers.find("Cache-Control")->second == "no-cache");
    auto sf = stored.frames();
    REQUIRE(sf.size() == fx.flag->frame_count());
    for (uint32_t f = 0; f < sf.size(); ++f) {
        CHECK(sf[f]->frame_header().index == f);
        CHECK(sf[f]->frame_header().source_frame == f);
        auto p = sf[f]->draco();
        auto want = fx.flag->encoded_frame(f);
        CHECK(std::equal(p.begin(), p.end(), want.begin(), want.end()));   // the texture's own FDRC buffer
    }
    // exact: the source positions bit for bit.
    auto exact = read_basis(c, path + "?precision=exact&version=" + V);
    REQUIRE(exact->frames == fx.flag->frame_count());
    CHECK(exact->precision == "exact");
    CHECK(std::memcmp(exact->positions.data(), fx.flag->positions().data(), exact->positions.size() * 4) == 0);

    auto versioned = c.Get(path + "?version=" + V + "&precision=exact");
    REQUIRE(versioned->status == 200);
    CHECK(versioned->get_header_value("ETag") == "\"" + V + "-exact\"");
    CHECK(versioned->get_header_value("Cache-Control") == "public, max-age=31536000, immutable");
    CHECK(versioned->get_header_value("Content-Type") == proto::kContentType);

    // 304 on a matching If-None-Match (also in a list, weak or *); 200 on another tag.
    for (std::string tag : {"\"" + V + "-exact\"", "\"x\", W/\"" + V + "-exact\"", std::string("*")}) {
        auto r = c.Get(path + "?version=" + V + "&precision=exact", {{"If-None-Match", tag}});
        INFO(tag);
        CHECK(r->status == 304);
        CHECK(r->body.empty());
        CHECK(r->get_header_value("ETag") == "\"" + V + "-exact\"");
    }
    CHECK(c.Get(path + "?version=" + V, {{"If-None-Match", "\"" + V + "-exact\""}})->status == 200);

    // Range: a slice of the same body; a suffix; past the end 416.
    auto part = c.Get(path + "?version=" + V + "&precision=exact", {{"Range", "bytes=100-4099"}});
    REQUIRE(part->status == 206);
    CHECK(part->body == versioned->body.substr(100, 4000));
    auto tail = c.Get(path + "?version=" + V + "&precision=exact", {{"Range", "bytes=-77"}});
    REQUIRE(tail->status == 206);
    CHECK(tail->body == versioned->body.substr(versioned->body.size() - 77));
    CHECK(c.Get(path + "?version=" + V, {{"Range", "bytes=99999999-"}})->status == 416);

    check_error(c.Get(path + "?version=0123"), 404, "version");
    CHECK(json::parse(c.Get(path + "?version=0123")->body)["error"]["code"] == "version_not_found");
    check_error(c.Get(path + "?precision=lossy"), 400, "precision");
    check_error(c.Get("/v1/textures/nope/basis"), 404);

    // Deleted: its basis goes with it.
    httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
    REQUIRE(c.Delete("/v1/textures/flag", auth)->status == 200);
    check_error(c.Get(path + "?version=" + V), 404);
}

// Issue 12: a weights frame is O(1) terms, so a weights stream never synthesizes
// (Player::set_frame_data(false)): the MorphCache computes nothing for it.
TEST_CASE("weights: a weights stream computes no morph frames") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto w = read_stream(c, "/v1/textures/flag/frames?n=600&seed=7&encoding=weights");
    REQUIRE(w.status == 200);
    size_t synthesized = 0;
    for (auto* m : w.frames()) synthesized += m->frame_header().synthesized() ? 1 : 0;
    REQUIRE(synthesized > 0);
    CHECK(d.metric("motexd_morph_cache_misses_total") == 0);
    CHECK(d.metric("motexd_morph_cache_entries") == 0);
}

TEST_CASE("weights: bad encodings and the texture list") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    check_error(c.Get("/v1/textures/flag/frames?n=10&encoding=weight"), 400, "encoding");
    check_error(c.Get("/v1/textures/flag/frames?n=10&encoding=weights&format=pc2"), 400, "encoding");
    check_error(c.Get("/v1/textures/flag/frames?n=10&encoding=weights&format=glb"), 400, "encoding");
    check_error(c.Get("/v1/textures/flag/stream?encoding=WEIGHTS"), 400, "encoding");
    auto list = json_of(c.Get("/v1/textures"));
    for (auto& t : list["textures"]) CHECK(t["encodings"] == json{"draco", "delta", "weights"});
}

TEST_CASE("weights: motex fetch and motex play reconstruct from the basis, fetch equals motex synth") {
    Fixture fx;
    Motexd d(fx.lib);
    const std::string motex = binary("motex").string();
    const std::string url = "http://127.0.0.1:" + std::to_string(d.port()) + "/v1/textures/flag";
    const std::string mtex = (fx.lib / "flag.mtex").string();
    auto r = run(motex + " fetch " + url + " --frames 500 --seed 11 --encoding weights -q -o " +
                 (fx.dir / "w.pc2").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    REQUIRE(run(motex + " synth " + mtex + " --frames 500 --seed 11 -o " + (fx.dir / "ref.pc2").string()).status == 0);
    REQUIRE(run(motex + " synth " + mtex + " --frames 1 --seed 11 -o " + (fx.dir / "topo").string()).status == 0);
    const fs::path obj = *fs::directory_iterator(fx.dir / "topo");
    auto w = read_pc2((fx.dir / "w.pc2").string(), obj.string(), 30);
    auto ref = read_pc2((fx.dir / "ref.pc2").string(), obj.string(), 30);
    REQUIRE(w.positions.size() == ref.positions.size());
    double worst = 0;
    for (size_t i = 0; i < w.positions.size(); ++i)
        worst = std::max(worst, std::fabs(double(w.positions[i]) - ref.positions[i]));
    INFO("fetch --encoding weights vs synth: " << worst / fx.diag << " of the diagonal");
    CHECK(worst <= 1e-6 * fx.diag);

    r = run(motex + " play " + url + " --fps 60 --seconds 2 --seed 3 --encoding weights -q");
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(r.output.find("frames:") != std::string::npos);
    CHECK(r.output.find("frames:       0 ") == std::string::npos);
}
