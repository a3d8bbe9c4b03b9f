// Live streams with `batch=K` (StreamPlan::batch): K frames per write, sent when the first is
// due, on a pacer and on a worker (--pacers 0), single and multiplexed. The frames are the same
// as without batching; only when they leave changes: never before the batch's first frame is due.
#include <catch2/catch.hpp>

#include <chrono>
#include <map>

#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;
using clock_type = std::chrono::steady_clock;

namespace {

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-batch") {}
};

// A live stream read until `frames` FRAMEs came, with each FRAME's arrival time.
struct Timed {
    StreamResult r;
    std::vector<clock_type::time_point> arrived;
};

Timed read_timed(httplib::Client& c, const std::string& path, size_t frames) {
    Timed t;
    size_t seen = 0;
    t.r = read_stream(c, path, [&](const StreamResult& s) {
        for (; seen < s.messages.size(); ++seen)
            if (s.messages[seen].is(proto::MsgType::Frame)) t.arrived.push_back(clock_type::now());
        return s.frames().size() >= frames;
    });
    return t;
}

double ms_between(clock_type::time_point a, clock_type::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

}   // namespace

TEST_CASE("batch: a live stream sends its frames 4 at a time, the same frames, never before the batch is due") {
    Fixture fx;
    const bool pacers = GENERATE(true, false);
    INFO((pacers ? "on a pacer" : "on a worker (--pacers 0)"));
    Motexd d(fx.lib, pacers ? std::vector<std::string>{} : std::vector<std::string>{"--pacers", "0"});
    auto c = d.client();
    constexpr size_t kFrames = 24;   // 6 batches
    constexpr double kPeriodMs = 1000.0 / 30;
    const Timed t = read_timed(c, "/v1/textures/flag/stream?seed=9&fps=30&encoding=weights&batch=4", kFrames);
    REQUIRE(t.r.status == 200);
    INFO(t.r.error);
    CHECK(t.r.hello()["batch"] == 4);
    REQUIRE(t.r.frames().size() == kFrames);
    REQUIRE(t.arrived.size() == kFrames);
    // The same frames as an unbatched body with the same seed.
    CHECK(frame_list(t.r) == frame_list(read_stream(c, "/v1/textures/flag/frames?n=24&seed=9&encoding=weights")));
    for (size_t i = 0; i < kFrames; ++i) CHECK(t.r.frames()[i]->frame_header().index == i);
    // A batch is one chunk, so its frames arrive together (unbatched: 3 periods apart).
    for (size_t g = 0; g < kFrames / 4; ++g) {
        INFO("batch " << g);
        CHECK(ms_between(t.arrived[4 * g], t.arrived[4 * g + 3]) < kPeriodMs);
    }
    // Batch g goes when frame 4g is due, never earlier: the last one 20 periods after the first
    // (kLate: how late the first batch may have been on a loaded machine, which shortens the span).
    constexpr double kLate = 40;
    CHECK(ms_between(t.arrived[0], t.arrived[20]) >= 20 * kPeriodMs - kLate);
    // Without batch, a frame leaves every period: no HELLO field.
    const Timed one = read_timed(c, "/v1/textures/flag/stream?seed=9&fps=30&encoding=weights", 7);
    CHECK_FALSE(one.r.hello().contains("batch"));
    REQUIRE(one.arrived.size() == 7);
    CHECK(ms_between(one.arrived[0], one.arrived[6]) >= 6 * kPeriodMs - kLate);
}

TEST_CASE("batch: sessions and multiplexed streams batch too, each instance's indices contiguous") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    const json s = json_of(c.Post("/v1/sessions", R"({"texture": "flag", "seed": "5"})", "application/json"));
    const std::string id = s["session"];
    const Timed session = read_timed(c, "/v1/sessions/" + id + "/stream?fps=30&batch=3&encoding=weights", 15);
    REQUIRE(session.r.status == 200);
    CHECK(session.r.hello()["batch"] == 3);
    REQUIRE(session.r.frames().size() == 15);
    CHECK(ms_between(session.arrived[0], session.arrived[12]) >= 12 * 1000.0 / 30 - 40);   // 4 batches later

    auto mux = read_stream(c, "/v1/textures/flag/streams?instances=3&seed=1&fps=60&batch=2&encoding=weights",
                           [](const StreamResult& r) { return r.frames().size() >= 30; });
    REQUIRE(mux.status == 200);
    CHECK(mux.hello()["batch"] == 2);
    std::map<uint16_t, std::vector<uint64_t>> lanes;
    for (const auto& m : mux.messages)
        if (m.is(proto::MsgType::Frame)) lanes[m.instance].push_back(m.frame_header().index);
    REQUIRE(lanes.size() == 3);
    for (const auto& [instance, indices] : lanes) {
        INFO("instance " << instance);
        REQUIRE(indices.size() == 10);
        for (size_t i = 0; i < indices.size(); ++i) CHECK(indices[i] == indices[0] + i);
    }
}

TEST_CASE("batch: outside 1..8 it is a 400 naming the parameter") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    for (const char* bad : {"0", "9", "-1", "two", "1.5"}) {
        INFO("batch=" << bad);
        check_error(c.Get(std::string("/v1/textures/flag/stream?batch=") + bad), 400, "batch");
        check_error(c.Get(std::string("/v1/textures/flag/streams?instances=2&batch=") + bad), 400, "batch");
    }
}
