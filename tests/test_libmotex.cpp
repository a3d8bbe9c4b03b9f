// The public API of libmotex (include/motex/), linked as the shared library a consumer links:
// errors as api::Error with their codes, determinism and agreement with the engine's player,
// cursor round-trips, terms that rebuild each frame exactly, on-demand transitions, analyze.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <functional>
#include <motex/motex.h>
#include <vector>

#include "core/runtime/morph_cache.h"
#include "core/runtime/player.h"
#include "core/tools/analysis.h"
#include "tests/test_support.h"

namespace api = motex::api;
using motex::test::TempDir;

namespace {

// A demo texture written to a file (the API opens files), kept with its engine twin.
struct DemoFile {
    std::shared_ptr<const motex::MotionTexture> engine;
    TempDir dir{"libmotex"};
    std::string path;
    explicit DemoFile(const std::string& demo) : engine(motex::test::demo_texture(demo)) {
        path = (dir / (demo + ".mtex")).string();
        std::ofstream out(path, std::ios::binary);
        out.write(reinterpret_cast<const char*>(engine->bytes().data()), std::streamsize(engine->bytes().size()));
    }
};

api::ErrorCode code_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const api::Error& e) {
        return e.code();
    }
    FAIL("no api::Error thrown");
    return api::ErrorCode::Internal;
}

std::vector<float> play(api::Player& p, size_t n, size_t per, std::vector<api::Frame>* frames = nullptr) {
    std::vector<float> out(n * per);
    for (size_t i = 0; i < n; ++i) {
        const api::Frame f = p.next(out.data() + i * per, per);
        if (frames) frames->push_back(f);
    }
    return out;
}

}   // namespace

TEST_CASE("libmotex: a missing, garbage or truncated file is a BadFile error naming it") {
    TempDir dir("libmotex-bad");
    try {
        api::Texture::open((dir / "none.mtex").string());
        FAIL("opened a missing file");
    } catch (const api::Error& e) {
        CHECK(e.code() == api::ErrorCode::BadFile);
        CHECK(std::string(e.what()).find("none.mtex") != std::string::npos);
    }
    const std::string garbage = (dir / "garbage.mtex").string();
    std::ofstream(garbage) << "not a motion texture at all, but long enough to have a header......";
    CHECK(code_of([&] { api::Texture::open(garbage); }) == api::ErrorCode::BadFile);

    DemoFile demo("flag");
    const std::string cut = (dir / "cut.mtex").string();
    std::ofstream(cut, std::ios::binary)
        .write(reinterpret_cast<const char*>(demo.engine->bytes().data()),
               std::streamsize(demo.engine->bytes().size() / 2));
    CHECK(code_of([&] { api::Texture::open(cut); }) == api::ErrorCode::BadFile);
}

TEST_CASE("libmotex: info and source frames are the texture's") {
    DemoFile demo("flag");
    const api::Texture tex = api::Texture::open(demo.path);
    const api::TextureInfo info = tex.info();
    CHECK(info.frames == demo.engine->frame_count());
    CHECK(info.vertices == demo.engine->vertex_count());
    CHECK(info.triangles * 3 == demo.engine->triangles().size());
    CHECK(info.transitions == demo.engine->transitions().size());
    CHECK(info.fps == demo.engine->fps());
    CHECK(info.version == demo.engine->version());
    CHECK(info.version.size() == 32);
    CHECK(info.loop == demo.engine->metadata()["stats"]["loop"].get<bool>());
    CHECK(tex.triangles().size() == demo.engine->triangles().size());

    const size_t per = size_t(info.vertices) * 3;
    std::vector<float> f(per);
    tex.source_frame(info.frames - 1, f.data(), f.size());
    CHECK(std::equal(f.begin(), f.end(), demo.engine->frame(info.frames - 1)));
    CHECK(code_of([&] { tex.source_frame(info.frames, f.data(), f.size()); }) == api::ErrorCode::BadArgument);
    CHECK(code_of([&] { tex.source_frame(0, f.data(), per - 1); }) == api::ErrorCode::BadArgument);
}

TEST_CASE("libmotex: a seed plays what the engine's player plays, and a short buffer does not advance") {
    DemoFile demo("tree");
    const api::Texture tex = api::Texture::open(demo.path);
    const size_t per = size_t(tex.info().vertices) * 3, n = size_t(motex::test::scaled(1500));
    auto player = api::Player::from_seed(tex, 5);
    std::vector<float> small(per - 1);
    CHECK(code_of([&] { player.next(small.data(), small.size()); }) == api::ErrorCode::BadArgument);
    std::vector<api::Frame> frames;
    const std::vector<float> got = play(player, n, per, &frames);
    CHECK(frames.front().index == 0);

    motex::Player engine(demo.engine, std::make_shared<motex::MorphCache>(), 5);
    size_t synthesized = 0;
    for (size_t i = 0; i < n; ++i) {
        const motex::PlayedFrame& e = engine.next();
        REQUIRE(std::equal(e.positions, e.positions + per, got.begin() + std::ptrdiff_t(i * per)));
        CHECK(frames[i].index == e.index);
        CHECK((frames[i].source_frame == api::kSynthesized) == (e.source_frame == motex::kNoFrame));
        synthesized += frames[i].source_frame == api::kSynthesized;
    }
    CHECK(synthesized > 0);
}

TEST_CASE("libmotex: a cursor resumes exactly, mid-transition too, and bad cursors are BadCursor") {
    DemoFile demo("flag");
    const api::Texture tex = api::Texture::open(demo.path);
    const size_t per = size_t(tex.info().vertices) * 3;
    auto player = api::Player::from_seed(tex, 3);
    bool mid_transition = false;
    for (int round = 0; round < motex::test::scaled(40); ++round) {
        const std::string cursor = player.cursor();
        CHECK(cursor.size() == 87);
        std::vector<api::Frame> a_frames, b_frames;
        auto resumed = api::Player::from_cursor(tex, cursor);
        const auto b = play(resumed, 30, per, &b_frames);
        const auto a = play(player, 30, per, &a_frames);
        REQUIRE(a == b);
        CHECK(a_frames.front().index == b_frames.front().index);
        mid_transition |= a_frames.front().source_frame == api::kSynthesized;
    }
    if (motex::test::scaled(40) == 40) CHECK(mid_transition);   // 1200 frames of flag hold some

    CHECK(code_of([&] { api::Player::from_cursor(tex, "not-a-cursor"); }) == api::ErrorCode::BadCursor);
    std::string forged = player.cursor();
    forged[10] = forged[10] == 'A' ? 'B' : 'A';
    CHECK(code_of([&] { api::Player::from_cursor(tex, forged); }) == api::ErrorCode::BadCursor);
    DemoFile other("tree");   // a valid cursor of another texture version
    const std::string theirs = api::Player::from_seed(api::Texture::open(other.path), 3).cursor();
    CHECK(code_of([&] { api::Player::from_cursor(tex, theirs); }) == api::ErrorCode::BadCursor);
}

TEST_CASE("libmotex: cursors are authenticated with set_cursor_key") {
    DemoFile demo("flag");
    const api::Texture tex = api::Texture::open(demo.path);
    const std::string made_with_builtin = api::Player::from_seed(tex, 1).cursor();
    CHECK(code_of([] { api::set_cursor_key("short"); }) == api::ErrorCode::BadArgument);
    api::set_cursor_key("a key of thirty-two bytes, or so");
    CHECK(code_of([&] { api::Player::from_cursor(tex, made_with_builtin); }) == api::ErrorCode::BadCursor);
    CHECK_NOTHROW(api::Player::from_cursor(tex, api::Player::from_seed(tex, 1).cursor()));
}

TEST_CASE("libmotex: each frame is exactly the sum of its terms over the source frames") {
    DemoFile demo("flag");
    const api::Texture tex = api::Texture::open(demo.path);
    const api::TextureInfo info = tex.info();
    const size_t per = size_t(info.vertices) * 3, n = size_t(motex::test::scaled(2000));
    std::vector<float> sources(size_t(info.frames) * per);
    for (uint32_t f = 0; f < info.frames; ++f) tex.source_frame(f, sources.data() + f * per, per);
    auto player = api::Player::from_seed(tex, 9);
    std::vector<float> frame(per);
    size_t multi = 0;
    for (size_t i = 0; i < n; ++i) {
        const api::Frame f = player.next(frame.data(), frame.size());
        REQUIRE(f.term_count >= 1);
        REQUIRE(f.term_count <= 4);
        double sum = 0;
        for (int k = 0; k < f.term_count; ++k) {
            sum += f.terms[k].weight;
            if (k > 0) REQUIRE(f.terms[k].frame > f.terms[k - 1].frame);
        }
        REQUIRE(std::abs(sum - 1) < 1e-5);
        if (f.source_frame != api::kSynthesized) REQUIRE((f.term_count == 1 && f.terms[0].frame == f.source_frame));
        multi += f.term_count > 1;
        size_t differ = 0;                   // counted, not one assertion per coordinate (sanitizer builds)
        for (size_t c = 0; c < per; ++c) {   // core/runtime/frame_terms.h apply(): in double, rounded once
            double x = 0;
            for (int k = 0; k < f.term_count; ++k)
                x += double(f.terms[k].weight) * double(sources[f.terms[k].frame * per + c]);
            differ += float(x) != frame[c];
        }
        INFO("frame " << i);
        REQUIRE(differ == 0);
    }
    CHECK(multi > 0);
}

TEST_CASE("libmotex: request_transition morphs to the target, and bad targets are BadArgument") {
    DemoFile demo("flag");
    const api::Texture tex = api::Texture::open(demo.path);
    const api::TextureInfo info = tex.info();
    const size_t per = size_t(info.vertices) * 3;
    auto player = api::Player::from_seed(tex, 2);
    std::vector<float> frame(per);
    uint32_t at = api::kSynthesized;
    while (at == api::kSynthesized) at = player.next(frame.data(), per).source_frame;
    uint32_t target = (at + info.frames / 2) % info.frames;
    while (!demo.engine->playable(target) || target + 1 >= info.frames) target = (target + 1) % info.frames;
    CHECK(code_of([&] { player.request_transition(info.frames); }) == api::ErrorCode::BadArgument);
    player.request_transition(target);
    bool landed = false, on_demand = false;
    for (int i = 0; i < 2000 && !landed; ++i) {
        const api::Frame f = player.next(frame.data(), per);
        on_demand |= f.on_demand;
        landed = f.on_demand && f.source_frame == target;
    }
    CHECK(on_demand);
    CHECK(landed);
}

TEST_CASE("libmotex: analyze reports the engine's figures") {
    DemoFile demo("flag");
    const api::Texture tex = api::Texture::open(demo.path);
    CHECK(code_of([&] { tex.analyze(1, 2); }) == api::ErrorCode::BadArgument);
    const uint64_t n = uint64_t(motex::test::scaled(2000));
    const api::Analysis a = tex.analyze(4, n);
    const motex::QualityReport r = motex::analyze_playback(demo.engine, 4, n);
    CHECK(a.frames == n);
    CHECK(a.finite);
    CHECK(a.accel_ratio == r.accel_ratio);
    CHECK(a.coverage == r.coverage);
    CHECK(a.coverage > 0);
    CHECK(a.synthesized_share == r.synthesized_share);
    CHECK(a.ks_speed == r.ks_speed);
    CHECK(a.transitions == r.transitions);
    CHECK(a.period == r.period);
}
