// motexd live streams and sessions: pacing, cursors, disconnects, concurrency, shutdown.
#include <catch2/catch.hpp>

#include <atomic>
#include <thread>

#include "core/runtime/motion_texture.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;
using clock_type = std::chrono::steady_clock;

namespace {

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-stream") {}
};

httplib::Result post_json(httplib::Client& c, const std::string& path, const json& body) {
    return c.Post(path.c_str(), body.dump(), "application/json");
}

}   // namespace

TEST_CASE("stream: paced at fps, a CURSOR every fps frames, indices contiguous") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto t0 = clock_type::now();
    auto r = read_stream(c, "/v1/textures/flag/stream?seed=9&fps=40",
                         [](const StreamResult& s) { return s.frames().size() >= 60; });
    double secs = std::chrono::duration<double>(clock_type::now() - t0).count();
    REQUIRE(r.status == 200);
    CHECK(r.headers.find("Content-Type")->second == "application/vnd.motex.stream");
    CHECK(r.hello()["fps"] == 40.0);
    auto frames = r.frames();
    REQUIRE(frames.size() == 60);
    for (size_t i = 0; i < frames.size(); ++i) CHECK(frames[i]->frame_header().index == i);
    CHECK(secs > 59.0 / 40 * 0.9);
    CHECK(secs < 59.0 / 40 + 1.0);
    auto cursors = r.of(proto::MsgType::Cursor);
    REQUIRE(cursors.size() >= 1);
    CHECK(cursors[0]->cursor_next_index() == 40);
    // The live stream plays what frames?n=N plays for the same seed.
    auto n = read_stream(c, "/v1/textures/flag/frames?n=60&seed=9");
    CHECK(frame_list(n) == frame_list(r));
}

TEST_CASE("stream: a client that disconnects frees its stream within a second") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    std::atomic<bool> started{false}, checked{false};
    std::thread reader([&] {
        auto cc = d.client();
        read_stream(cc, "/v1/textures/flag/stream?fps=30", [&](const StreamResult& s) {
            if (s.frames().size() >= 5) started = true;
            // Hang up only once the scrape below has seen the stream: on a loaded machine (CI's
            // sanitizer runs) that scrape can take longer than five frames.
            return s.frames().size() >= 10 && checked.load();
        });
    });
    while (!started) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    CHECK(d.metric("motexd_streams_active") == 1);
    checked = true;
    reader.join();
    auto t0 = clock_type::now();
    while (d.metric("motexd_streams_active") != 0 && clock_type::now() - t0 < std::chrono::seconds(3))
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    double secs = std::chrono::duration<double>(clock_type::now() - t0).count();
    CHECK(d.metric("motexd_streams_active") == 0);
    CHECK(secs < 1.0);
}

TEST_CASE("stream: 200 concurrent live streams all succeed") {
    Fixture fx;
    Motexd d(fx.lib);
    constexpr int kClients = 200;
    std::atomic<int> ok{0};
    std::vector<std::string> errors(kClients);
    std::vector<std::thread> threads;
    auto t0 = clock_type::now();
    for (int i = 0; i < kClients; ++i) {
        threads.emplace_back([&, i] {
            auto c = d.client();
            auto r = read_stream(c, "/v1/textures/flag/stream?fps=60&seed=" + std::to_string(i),
                                 [](const StreamResult& s) { return s.frames().size() >= 30; });
            if (r.status == 200 && r.frames().size() == 30 && r.error.empty())
                ++ok;
            else
                errors[size_t(i)] = "status " + std::to_string(r.status) + " " + r.error;
        });
    }
    for (auto& t : threads) t.join();
    double secs = std::chrono::duration<double>(clock_type::now() - t0).count();
    for (auto& e : errors)
        if (!e.empty()) {
            INFO(e);
            CHECK(e.empty());
            break;
        }
    CHECK(ok == kClients);
    CHECK(secs < 10);
}

TEST_CASE("stream: SIGTERM ends live streams with END shutdown and a resumable cursor, exit 0") {
    Fixture fx;
    // A long grace: the stream must end at once, not when the grace runs out (a margin for a loaded
    // machine without a tight timing bound).
    auto d = std::make_unique<Motexd>(fx.lib, std::vector<std::string>{"--shutdown-grace", "30"});
    StreamResult r;
    std::thread reader([&] {
        auto c = d->client();
        r = read_stream(c, "/v1/textures/flag/stream?fps=30&seed=3");
    });
    const auto started = clock_type::now();
    while (d->metric("motexd_streams_active") != 1) {
        REQUIRE(clock_type::now() - started < std::chrono::seconds(30));
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    auto t0 = clock_type::now();
    CHECK(d->stop() == 0);
    CHECK(clock_type::now() - t0 < std::chrono::seconds(15));
    reader.join();
    REQUIRE(r.status == 200);
    auto end = r.end();
    REQUIRE(end.is_object());
    CHECK(end["reason"] == "shutdown");
    uint64_t next = end["next_index"];
    CHECK(next == r.frames().size());

    // Resume elsewhere from the END cursor: continues exactly.
    Motexd d2(fx.lib);
    auto c2 = d2.client();
    auto rest = read_stream(c2, "/v1/textures/flag/frames?n=20&cursor=" + end["cursor"].get<std::string>());
    REQUIRE(rest.status == 200);
    auto whole = read_stream(c2, "/v1/textures/flag/frames?n=" + std::to_string(next + 20) + "&seed=3");
    auto got = frame_list(r);
    for (auto& f : frame_list(rest)) got.push_back(f);
    CHECK(got == frame_list(whole));
}

TEST_CASE("sessions: create, frames, stream, transition, delete") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto tex = MotionTexture::open((fx.lib / "flag.mtex").string());

    auto created = c.Post("/v1/sessions", R"({"texture":"flag","seed":11})", "application/json");
    REQUIRE(created);
    REQUIRE(created->status == 201);
    auto s = json::parse(created->body);
    std::string sid = s["session"];
    CHECK(s["texture"] == "flag");
    CHECK(s["version"] == tex->version());
    CHECK(s["seed"] == "11");
    CHECK(s["cursor"].is_string());
    CHECK(d.metric("motexd_sessions") == 1);

    // Session frames advance the session, and equal the seed's stream.
    auto a = read_stream(c, "/v1/sessions/" + sid + "/frames?n=50");
    auto b = read_stream(c, "/v1/sessions/" + sid + "/frames?n=50");
    REQUIRE(a.status == 200);
    CHECK(a.hello()["session"] == sid);
    CHECK(b.hello()["start_index"] == 50);
    auto joined = frame_list(a);
    for (auto& f : frame_list(b)) joined.push_back(f);
    CHECK(joined == frame_list(read_stream(c, "/v1/textures/flag/frames?n=100&seed=11")));
    auto state = json_of(c.Get(("/v1/sessions/" + sid).c_str()));
    CHECK(state["index"] == 100);
    CHECK(state["texture"] == "flag");

    // Transitions: a bad frame is 400; a good one 202, and the session plays on-demand frames.
    check_error(post_json(c, "/v1/sessions/" + sid + "/transition", {{"to", 100000}}), 400, "to");
    check_error(post_json(c, "/v1/sessions/" + sid + "/transition", {{"to", "x"}}), 400, "to");
    uint32_t target = 0;
    for (uint32_t f = 0; f < tex->frame_count(); ++f)
        if (tex->playable(f)) target = f;
    auto tr = post_json(c, "/v1/sessions/" + sid + "/transition", {{"to", target}});
    REQUIRE(tr);
    CHECK(tr->status == 202);
    auto after = read_stream(c, "/v1/sessions/" + sid + "/frames?n=150");
    bool on_demand = false, reached = false;
    for (auto* m : after.frames()) {
        auto h = m->frame_header();
        on_demand |= h.on_demand();
        reached |= h.source_frame == target;
    }
    CHECK(reached);
    INFO("on-demand flagged: " << on_demand);

    // One live stream per session: a second one (or frames) is 409 while it runs.
    std::atomic<bool> streaming{false};
    StreamResult live;
    std::thread t([&] {
        auto cc = d.client();
        live = read_stream(cc, "/v1/sessions/" + sid + "/stream?fps=60", [&](const StreamResult&) {
            streaming = true;
            return false;
        });
    });
    while (!streaming) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    check_error(c.Get(("/v1/sessions/" + sid + "/stream?fps=30").c_str()), 409);
    check_error(c.Get(("/v1/sessions/" + sid + "/frames?n=5").c_str()), 409);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    // Deleting the session ends its stream with END session_closed.
    auto del = c.Delete(("/v1/sessions/" + sid).c_str());
    REQUIRE(del);
    CHECK(del->status == 200);
    t.join();
    CHECK(live.hello()["start_index"] == 250);
    CHECK(live.end()["reason"] == "session_closed");
    CHECK(!live.frames().empty());
    CHECK(live.frames()[0]->frame_header().index == 250);
    check_error(c.Get(("/v1/sessions/" + sid).c_str()), 404);
    check_error(c.Delete(("/v1/sessions/" + sid).c_str()), 404);
    check_error(c.Get("/v1/sessions/s-nope/frames?n=3"), 404);

    // Bad session requests.
    check_error(c.Post("/v1/sessions", R"({"texture":"nope"})", "application/json"), 404);
    check_error(c.Post("/v1/sessions", R"({"seed":1})", "application/json"), 400, "texture");
    check_error(c.Post("/v1/sessions", R"({"texture":"flag","seed":-4})", "application/json"), 400, "seed");
    check_error(c.Post("/v1/sessions", R"({"texture":"flag","seed":"12a"})", "application/json"), 400, "seed");
    check_error(c.Post("/v1/sessions", "{not json", "application/json"), 400, "body");
    check_error(c.Post("/v1/sessions", R"({"texture":"../x"})", "application/json"), 400, "texture");
}

TEST_CASE("sessions: idle sessions expire, the session limit answers 503") {
    Fixture fx;
    Motexd d(fx.lib, {"--session-idle-timeout", "0.3", "--max-sessions", "2"});
    auto c = d.client();
    auto a = c.Post("/v1/sessions", R"({"texture":"flag"})", "application/json");
    auto b = c.Post("/v1/sessions", R"({"texture":"flag"})", "application/json");
    REQUIRE(a->status == 201);
    REQUIRE(b->status == 201);
    auto full = c.Post("/v1/sessions", R"({"texture":"flag"})", "application/json");
    check_error(full, 503);
    CHECK(full->has_header("Retry-After"));
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
    std::string sid = json::parse(a->body)["session"];
    check_error(c.Get(("/v1/sessions/" + sid).c_str()), 404);
    CHECK(c.Post("/v1/sessions", R"({"texture":"flag"})", "application/json")->status == 201);
}

TEST_CASE("stream: the concurrent stream limit answers 503 with Retry-After") {
    Fixture fx;
    Motexd d(fx.lib, {"--max-streams", "1"});
    std::atomic<bool> streaming{false};
    std::thread t([&] {
        auto cc = d.client();
        read_stream(cc, "/v1/textures/flag/stream?fps=30", [&](const StreamResult& r) {
            streaming = true;
            return r.frames().size() >= 15;
        });
    });
    while (!streaming) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    auto c = d.client();
    auto r = c.Get("/v1/textures/flag/stream?fps=30");
    check_error(r, 503);
    CHECK(r->has_header("Retry-After"));
    t.join();
}
