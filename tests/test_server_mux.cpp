// Multiplexed live streams (proto/STREAM.md "Multiplexed streams", server/mux_api.cpp) against
// the real motexd: each instance equals its own single stream (every encoding), a cursor
// resumes one instance exactly, a session instance takes on-demand transitions and ends alone,
// 1,024 instances in one stream slot, texture_removed ends them all, and the errors.
#include <catch2/catch.hpp>

#include <csignal>
#include <map>
#include <thread>

#include "tests/raw_http.h"
#include "tests/sanitized.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;

namespace {

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-mux") {}
};

// A multiplexed (or single) stream read over a raw socket until `enough` says so or it ends.
struct Mux {
    int status = 0;
    std::string body;   // the error body, when status != 200
    json hello;
    std::map<uint16_t, std::vector<proto::Message>> by_instance;   // FRAME, CURSOR, END per instance
    bool complete = false;                                         // the last chunk came
    std::vector<const proto::Message*> frames(uint16_t i) const {
        std::vector<const proto::Message*> out;
        if (auto it = by_instance.find(i); it != by_instance.end())
            for (auto& m : it->second)
                if (m.is(proto::MsgType::Frame)) out.push_back(&m);
        return out;
    }
    const proto::Message* end(uint16_t i) const {
        if (auto it = by_instance.find(i); it != by_instance.end())
            for (auto& m : it->second)
                if (m.is(proto::MsgType::End)) return &m;
        return nullptr;
    }
};

// `headers_only` keeps each FRAME's 28-byte header, not its payload: a 1,024-instance draco
// stream is 2.7 MB a tick, which a sanitized reader on a loaded machine cannot also keep.
Mux read_mux(int port, const std::string& request, const std::function<bool(const Mux&)>& enough,
             const std::function<void()>& after_hello = {}, bool headers_only = false) {
    Mux out;
    RawConn conn(port);
    REQUIRE(conn.ok());
    REQUIRE(conn.send(request));
    std::string raw;
    size_t head_end = std::string::npos;
    size_t chunk_left = 0;     // bytes of the current chunk not yet fed to the decoder
    bool chunk_crlf = false;   // the CRLF after a chunk's data is next
    proto::StreamDecoder dec;
    char buf[65536];
    while (conn.readable(10000)) {
        const ssize_t n = ::recv(conn.fd(), buf, sizeof buf, 0);
        if (n <= 0) break;
        raw.append(buf, size_t(n));
        size_t pos = 0;
        if (head_end == std::string::npos) {
            head_end = raw.find("\r\n\r\n");
            if (head_end == std::string::npos) continue;
            out.status = std::stoi(raw.substr(9, 3));
            pos = head_end + 4;
        }
        if (out.status != 200) continue;   // read the error body to the close
        // Dechunk as the bytes come (a tick is one chunk of up to megabytes): the buffers stay small.
        for (;;) {
            if (chunk_left > 0) {
                const size_t take = std::min(chunk_left, raw.size() - pos);
                dec.feed(raw.data() + pos, take);
                pos += take;
                chunk_left -= take;
                if (chunk_left > 0) break;
                chunk_crlf = true;
            }
            if (chunk_crlf) {
                if (raw.size() - pos < 2) break;
                pos += 2;
                chunk_crlf = false;
            }
            const size_t eol = raw.find("\r\n", pos);
            if (eol == std::string::npos) break;
            chunk_left = std::stoul(raw.substr(pos, eol - pos), nullptr, 16);
            pos = eol + 2;
            if (chunk_left == 0) {
                out.complete = true;
                break;
            }
        }
        raw.erase(0, pos);
        while (auto m = dec.next()) {
            if (m->is(proto::MsgType::Hello)) {
                out.hello = json::parse(m->text());
                if (after_hello) after_hello();
            } else {
                if (headers_only && m->is(proto::MsgType::Frame)) m->payload.resize(proto::kFrameHeaderSize);
                out.by_instance[m->instance].push_back(std::move(*m));
            }
        }
        if (out.complete || (enough && enough(out))) break;
    }
    if (out.status != 200 && head_end != std::string::npos) out.body = raw.substr(head_end + 4);
    return out;
}

std::string get(const std::string& path) {
    return "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
}
std::string post(const std::string& path, const json& body) {
    const std::string b = body.dump();
    return "POST " + path +
        " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: " +
        std::to_string(b.size()) + "\r\n\r\n" + b;
}

// Every instance has at least n frames.
std::function<bool(const Mux&)> frames_each(size_t k, size_t n) {
    return [k, n](const Mux& m) {
        for (uint16_t i = 0; i < k; ++i)
            if (m.frames(i).size() < n) return false;
        return true;
    };
}

// What a frame is, for comparing two streams: index, source frame, flags, payload.
std::vector<std::tuple<uint64_t, uint32_t, uint32_t, std::vector<uint8_t>>> seq(
    const std::vector<const proto::Message*>& frames, size_t n) {
    std::vector<std::tuple<uint64_t, uint32_t, uint32_t, std::vector<uint8_t>>> out;
    for (size_t i = 0; i < n && i < frames.size(); ++i) {
        const auto h = frames[i]->frame_header();
        out.emplace_back(h.index, h.source_frame, h.flags, frames[i]->payload);
    }
    return out;
}

void check_error_body(const Mux& m, int status, const std::string& parameter) {
    INFO(m.body);
    CHECK(m.status == status);
    const auto j = json::parse(m.body.substr(m.body.find('{')), nullptr, false);
    REQUIRE(j.is_object());
    CHECK(j["error"]["message"].is_string());
    if (!parameter.empty()) CHECK(j["error"].value("parameter", "") == parameter);
}

}   // namespace

TEST_CASE("mux: each instance plays exactly its own single stream, in every encoding", "[server][mux]") {
    Fixture f;
    Motexd d(f.lib);
    for (const std::string enc : {"weights", "draco", "delta"}) {
        INFO("encoding " << enc);
        constexpr size_t k = 4, n = 125;   // past the first CURSOR (every fps frames)
        const Mux m = read_mux(d.port(), get("/v1/textures/flag/streams?instances=4&seed=100&fps=120&encoding=" + enc),
                               frames_each(k, n));
        REQUIRE(m.status == 200);
        CHECK(m.hello["mux"] == true);
        REQUIRE(m.hello["instances"].size() == k);
        for (uint16_t i = 0; i < k; ++i) {
            CHECK(m.hello["instances"][i]["seed"] == std::to_string(100 + i));
            const Mux one = read_mux(
                d.port(), get("/v1/textures/flag/stream?seed=" + std::to_string(100 + i) + "&fps=120&encoding=" + enc),
                frames_each(1, n));
            REQUIRE(one.status == 200);
            CHECK_FALSE(one.hello.contains("mux"));
            CHECK(seq(m.frames(i), n) == seq(one.frames(0), n));
            // Its CURSOR is the single stream's too (same position, same MAC).
            auto cursor_of = [](const std::vector<proto::Message>& msgs) {
                for (auto& x : msgs)
                    if (x.is(proto::MsgType::Cursor)) return x.payload;
                return std::vector<uint8_t>{};
            };
            CHECK_FALSE(cursor_of(m.by_instance.at(i)).empty());
            CHECK(cursor_of(m.by_instance.at(i)) == cursor_of(one.by_instance.at(0)));
        }
        // Instances are independent: different seeds, different sequences.
        CHECK(seq(m.frames(0), n) != seq(m.frames(1), n));
    }
}

TEST_CASE("mux: a cursor resumes one instance exactly, beside a seed and a drawn seed", "[server][mux]") {
    Fixture f;
    Motexd d(f.lib);
    // A single stream cut after its first CURSOR, and what followed it.
    const Mux one =
        read_mux(d.port(), get("/v1/textures/flag/stream?seed=9&fps=120&encoding=weights"), frames_each(1, 135));
    std::string cursor;
    uint64_t next = 0;
    for (auto& x : one.by_instance.at(0))
        if (x.is(proto::MsgType::Cursor) && cursor.empty()) {
            next = x.cursor_next_index();
            cursor = std::string(x.cursor_text());
        }
    REQUIRE_FALSE(cursor.empty());
    const json body = {{"instances", json::array({json{{"seed", "7"}}, json{{"cursor", cursor}}, json::object()})},
                       {"encoding", "weights"},
                       {"fps", 120}};
    const Mux m = read_mux(d.port(), post("/v1/textures/flag/streams", body), frames_each(3, 10));
    REQUIRE(m.status == 200);
    REQUIRE(m.hello["instances"].size() == 3);
    CHECK(m.hello["instances"][1]["start_index"] == next);
    const auto resumed = m.frames(1);
    REQUIRE(resumed.size() >= 10);
    CHECK(resumed[0]->frame_header().index == next);
    // The frames after the cursor, as the uncut stream had them.
    std::vector<const proto::Message*> after;
    for (auto* x : one.frames(0))
        if (x->frame_header().index >= next) after.push_back(x);
    CHECK(seq(resumed, 10) == seq(after, 10));
    CHECK(m.hello["instances"][0]["seed"] == "7");
    CHECK(m.hello["instances"][2]["seed"].get<std::string>() != "");
}

TEST_CASE("mux: a session instance takes on-demand transitions and ends alone", "[server][mux]") {
    Fixture f;
    Motexd d(f.lib);
    auto c = d.client();
    const json s = json_of(c.Post("/v1/sessions", R"({"texture": "flag", "seed": "5"})", "application/json"));
    const std::string id = s["session"];
    const json body = {{"instances", json::array({json{{"seed", "1"}}, json{{"session", id}}})}, {"fps", 60}};
    bool asked = false, deleted = false;
    const Mux m = read_mux(d.port(), post("/v1/textures/flag/streams", body), [&](const Mux& x) {
        const auto fr = x.frames(1);
        if (!asked && fr.size() >= 5) {
            asked = true;
            auto cc = d.client();
            auto r = cc.Post(("/v1/sessions/" + id + "/transition").c_str(), R"({"to": 40})", "application/json");
            CHECK((r && r->status == 202));
        }
        bool on_demand = false;
        for (auto* fm : fr) on_demand |= fm->frame_header().on_demand();
        if (on_demand && !deleted) {
            deleted = true;
            auto cc = d.client();
            auto r = cc.Delete(("/v1/sessions/" + id).c_str());
            CHECK((r && r->status == 200));
        }
        return x.end(1) != nullptr && x.frames(0).size() >= x.frames(1).size() + 10;
    });
    REQUIRE(m.status == 200);
    REQUIRE(m.end(1));
    CHECK(json::parse(m.end(1)->text())["reason"] == "session_closed");
    CHECK(m.end(0) == nullptr);   // the seeded instance played on
    // A session streams in one place at a time: a second claim is a conflict.
    const json s2 = json_of(c.Post("/v1/sessions", R"({"texture": "flag"})", "application/json"));
    const std::string id2 = s2["session"];
    bool tried = false;
    read_mux(d.port(), post("/v1/textures/flag/streams", json{{"instances", json::array({json{{"session", id2}}})}}),
             [&](const Mux& x) {
                 if (!tried && x.frames(0).size() >= 2) {
                     tried = true;
                     const Mux again =
                         read_mux(d.port(),
                                  post("/v1/textures/flag/streams",
                                       json{{"instances", json::array({json::object(), json{{"session", id2}}})}}),
                                  {});
                     check_error_body(again, 409, "");
                 }
                 return tried;
             });
    CHECK(tried);
}

TEST_CASE("mux: 1,024 weights instances in one stream slot, every instance contiguous", "[server][mux]") {
    Fixture f;
    Motexd d(f.lib);
    constexpr size_t k = 1024;
    double active = -1;
    const Mux m = read_mux(d.port(), get("/v1/textures/flag/streams?instances=1024&encoding=weights&fps=30"),
                           frames_each(k, 3), [&] { active = d.metric("motexd_streams_active"); });
    REQUIRE(m.status == 200);
    CHECK(active == 1);
    REQUIRE(m.hello["instances"].size() == k);
    for (uint16_t i = 0; i < k; ++i) {
        const auto fr = m.frames(i);
        REQUIRE(fr.size() >= 3);
        const uint64_t start = m.hello["instances"][i]["start_index"];
        for (size_t j = 0; j < fr.size(); ++j) REQUIRE(fr[j]->frame_header().index == start + j);
    }
}

TEST_CASE("mux: texture_removed ends every instance, then the response", "[server][mux]") {
    Fixture f;
    Motexd d(f.lib, f.auth());
    bool removed = false;
    const Mux m = read_mux(d.port(), get("/v1/textures/flag/streams?instances=3&fps=60"), [&](const Mux& x) {
        if (!removed && x.frames(2).size() >= 3) {
            removed = true;
            auto c = d.client();
            httplib::Headers h{{"Authorization", "Bearer test-token"}};
            auto r = c.Delete("/v1/textures/flag", h);
            CHECK((r && r->status == 200));
        }
        return false;   // to the end of the response
    });
    REQUIRE(m.status == 200);
    CHECK(m.complete);
    for (uint16_t i = 0; i < 3; ++i) {
        REQUIRE(m.end(i));
        CHECK(json::parse(m.end(i)->text())["reason"] == "texture_removed");
    }
}

TEST_CASE("mux: bad requests get JSON errors naming the parameter or the instance", "[server][mux]") {
    Fixture f;
    Motexd d(f.lib, {"--max-mux-instances", "8"});
    check_error_body(read_mux(d.port(), get("/v1/textures/flag/streams"), {}), 400, "instances");
    check_error_body(read_mux(d.port(), get("/v1/textures/flag/streams?instances=0"), {}), 400, "instances");
    check_error_body(read_mux(d.port(), get("/v1/textures/flag/streams?instances=9"), {}), 400, "instances");
    check_error_body(read_mux(d.port(), get("/v1/textures/nope/streams?instances=2"), {}), 404, "");
    check_error_body(read_mux(d.port(), get("/v1/textures/flag/streams?instances=2&encoding=zip"), {}), 400,
                     "encoding");
    const auto bad = [&](const json& instances, const std::string& param) {
        check_error_body(read_mux(d.port(), post("/v1/textures/flag/streams", json{{"instances", instances}}), {}), 400,
                         param);
    };
    bad(json::array({json::object(), json{{"seed", "-3"}}}), "instances[1]");
    bad(json::array({json{{"cursor", "not-a-cursor"}}}), "instances[0]");
    bad(json::array({json{{"seed", 1}, {"cursor", "x"}}}), "instances[0]");
    bad(json::array({json{{"colour", "red"}}}), "instances[0]");
    bad(json::array({1, 2}), "instances[0]");
    bad(json::array(), "instances");
    bad("three", "instances");
    check_error_body(
        read_mux(d.port(),
                 post("/v1/textures/flag/streams", json{{"instances", json::array({json{{"session", "s-none"}}})}}),
                 {}),
        404, "");
    // Written by the pacers only.
    Motexd workers(f.lib, {"--pacers", "0"});
    check_error_body(read_mux(workers.port(), get("/v1/textures/flag/streams?instances=2"), {}), 501, "");
}

TEST_CASE("mux: a tick larger than the send budget does not end the stream (1,024 draco, delta keys)",
          "[server][mux]") {
    // 2.7 MB a draco tick: a sanitized reader takes a fifth of the rate (it copies each byte
    // three times at 3-15x the cost, and falling 4 ticks behind ends its stream by design).
    const std::string fps = kSanitized ? "1" : "5";
    const size_t ticks = kSanitized ? 8 : 20;
    Fixture f;
    Motexd d(f.lib);
    for (const std::string enc : {"draco", "delta"}) {
        INFO("encoding " << enc);
        const Mux m =
            read_mux(d.port(), get("/v1/textures/flag/streams?instances=1024&fps=" + fps + "&encoding=" + enc),
                     frames_each(1024, ticks), {}, true);
        REQUIRE(m.status == 200);
        for (uint16_t i = 0; i < 1024; ++i) {
            INFO("instance " << i << " END " << (m.end(i) ? m.end(i)->text() : "none"));
            REQUIRE(m.end(i) == nullptr);
            REQUIRE(m.frames(i).size() >= ticks);
        }
    }
}

TEST_CASE("mux: after motexd itself stalls, its catch-up does not count against a reader that keeps up",
          "[server][mux]") {
    // 256 draco instances are ~0.7 MB a tick, so the send budget is 2.8 MB (4 ticks); at 30 fps
    // a 0.6 s stall of the whole daemon (SIGSTOP) leaves 18 ticks due at once. Sent back to back
    // they were ~12 MB unread: END "limit" for a reader that never fell behind. A sanitized
    // reader cannot take 21 MB/s: there the test only runs the code (4 fps, one tick due).
    Fixture f;
    Motexd d(f.lib);
    bool stalled = false;
    const Mux m = read_mux(
        d.port(),
        get(std::string("/v1/textures/flag/streams?instances=256&encoding=draco&fps=") + (kSanitized ? "4" : "30")),
        [&](const Mux& x) {
            if (!stalled && x.frames(0).size() >= 10) {
                stalled = true;
                ::kill(d.pid(), SIGSTOP);
                std::this_thread::sleep_for(std::chrono::milliseconds(600));
                ::kill(d.pid(), SIGCONT);
            }
            return frames_each(256, kSanitized ? 16 : 60)(x);
        },
        {}, true);
    REQUIRE(m.status == 200);
    REQUIRE(stalled);
    for (uint16_t i = 0; i < 256; ++i) {
        INFO("instance " << i << " END " << (m.end(i) ? m.end(i)->text() : "none"));
        REQUIRE(m.end(i) == nullptr);
        REQUIRE(m.frames(i).size() >= (kSanitized ? 16u : 60u));
    }
}
