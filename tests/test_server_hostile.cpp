// motexd against hostile requests (issue 10, the daemon part): bounded request memory, Range
// edges, sessions, DELETE after replace, static files, slowloris, random default seeds.
// Real motexd on an ephemeral port; raw sockets where httplib::Client would not send the bytes.
#include <catch2/catch.hpp>
#include <cstdlib>

#include <atomic>
#include <set>
#include <thread>

#include "core/io/pc2.h"
#include "core/runtime/morph_cache.h"
#include "core/runtime/player.h"
#include "tests/raw_http.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;

namespace {

const std::string kToken = "hostile-token";

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-hostile", kToken) {}
};

httplib::Headers bearer() { return {{"Authorization", "Bearer " + kToken}}; }

json error_of(const RawResponse& r) {
    auto j = json::parse(r.body, nullptr, false);
    REQUIRE(j.is_object());
    REQUIRE(j.contains("error"));
    return j["error"];
}

}   // namespace

TEST_CASE("hostile: a 200 MB chunked POST is refused with 413 at the body limit, RSS stays flat") {
    Fixture fx;
    Motexd d(fx.lib);
    const uint64_t before = peak_rss(d.pid());
    RawConn conn(d.port());
    REQUIRE(conn.ok());
    REQUIRE(
        conn.send("POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                  "Transfer-Encoding: chunked\r\n\r\n"));
    const std::string chunk = "100000\r\n" + std::string(0x100000, ' ') + "\r\n";   // 1 MiB of JSON whitespace
    size_t sent = 0;
    while (sent < (size_t(200) << 20) && !conn.readable(0) && conn.send(chunk)) sent += 0x100000;
    auto r = parse_raw(conn.read_all());
    INFO("sent " << sent << " bytes; answer: " << r.head);
    CHECK(r.status == 413);
    CHECK(error_of(r)["code"] == "too_large");
    CHECK(error_of(r).contains("request_id"));
    CHECK(sent < (size_t(200) << 20));   // stopped long before the end
    const uint64_t after = peak_rss(d.pid());
    INFO("VmHWM before " << before << " after " << after);
    CHECK(after < before + (uint64_t(64) << 20));
    CHECK(d.client().Get("/healthz")->status == 200);
}

TEST_CASE("hostile: compressed request bodies are refused with 415") {
    Fixture fx;
    Motexd d(fx.lib);
    RawConn conn(d.port());
    conn.send("POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Encoding: gzip\r\nContent-Length: 4\r\n\r\nabcd");
    auto r = parse_raw(conn.read_all());
    CHECK(r.status == 415);
    CHECK(error_of(r)["code"] == "unsupported_media_type");
}

TEST_CASE("hostile: too many or too large headers get 431 with JSON") {
    Fixture fx;
    Motexd d(fx.lib, {"--max-header-count", "50", "--max-header-bytes", "16384"});
    {
        std::string req = "GET /healthz HTTP/1.1\r\nHost: x\r\n";
        for (int i = 0; i < 60; ++i) req += "X-H" + std::to_string(i) + ": 1\r\n";
        RawConn conn(d.port());
        conn.send(req + "\r\n");
        auto r = parse_raw(conn.read_all());
        CHECK(r.status == 431);
        CHECK(error_of(r)["code"] == "too_many_headers");
        CHECK(!r.header("X-Request-Id").empty());
    }
    {
        RawConn conn(d.port());
        // 64 MB of one header, never finished: refused once it passes 16 KiB, not buffered.
        conn.send("GET /healthz HTTP/1.1\r\nX-Big: ");
        size_t sent = 0;
        while (sent < (64u << 20) && !conn.readable(0) && conn.send(std::string(8192, 'a'))) sent += 8192;
        auto r = parse_raw(conn.read_all());
        CHECK(r.status == 431);
        CHECK(sent < (64u << 20));   // cut off (after a bounded drain), not read to the end
    }
    // 40 headers are fine.
    std::string req = "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n";
    for (int i = 0; i < 40; ++i) req += "X-H" + std::to_string(i) + ": 1\r\n";
    RawConn conn(d.port());
    conn.send(req + "\r\n");
    CHECK(parse_raw(conn.read_all()).status == 200);
}

TEST_CASE("hostile: a POST with no Content-Length is answered at once") {
    Fixture fx;
    Motexd d(fx.lib, fx.auth());
    RawConn conn(d.port());
    conn.send("POST /v1/library/reload HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + kToken + "\r\n\r\n");
    // Before: httplib read the body until the peer closed (10 s), then answered 400.
    REQUIRE(conn.readable(5000));
    std::string raw;
    char buf[4096];
    ssize_t n = ::recv(conn.fd(), buf, sizeof buf, 0);
    if (n > 0) raw.assign(buf, size_t(n));
    CHECK(parse_raw(raw).status == 200);
}

TEST_CASE("hostile: Range edges: clamp, 416 with bytes */len, other units ignored, multipart totals") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    const std::string url = "/v1/textures/flag/frames?n=30&seed=5";
    auto whole = c.Get(url);
    REQUIRE(whole);
    REQUIRE(whole->status == 200);
    const std::string body = whole->body;
    const size_t len = body.size();
    const std::string slen = std::to_string(len);

    auto past = c.Get(url, {{"Range", "bytes=100000000-"}});
    REQUIRE(past);
    CHECK(past->status == 416);
    CHECK(past->get_header_value("Content-Range") == "bytes */" + slen);
    auto j = json::parse(past->body);
    CHECK(j["error"]["code"] == "range_not_satisfiable");
    CHECK(j["error"]["request_id"] == past->get_header_value("X-Request-Id"));

    auto at_end = c.Get(url, {{"Range", "bytes=" + slen + "-"}});
    REQUIRE(at_end);
    CHECK(at_end->status == 416);

    auto clamp = c.Get(url, {{"Range", "bytes=0-999999999"}});
    REQUIRE(clamp);
    CHECK(clamp->status == 206);
    CHECK(clamp->get_header_value("Content-Range") == "bytes 0-" + std::to_string(len - 1) + "/" + slen);
    CHECK(clamp->get_header_value("Content-Length") == slen);
    CHECK(clamp->body == body);

    auto suffix = c.Get(url, {{"Range", "bytes=-999999999"}});
    REQUIRE(suffix);
    CHECK(suffix->status == 206);
    CHECK(suffix->body == body);

    auto items = c.Get(url, {{"Range", "items=0-5"}});
    REQUIRE(items);
    CHECK(items->status == 200);
    CHECK(items->body == body);

    auto multi = c.Get(url, {{"Range", "bytes=0-9, 100-109"}});
    REQUIRE(multi);
    CHECK(multi->status == 206);
    CHECK(multi->get_header_value("Content-Type").rfind("multipart/byteranges; boundary=", 0) == 0);
    CHECK(multi->body.find("Content-Range: bytes 0-9/" + slen + "\r\n\r\n" + body.substr(0, 10) + "\r\n") !=
          std::string::npos);
    CHECK(multi->body.find("Content-Range: bytes 100-109/" + slen + "\r\n\r\n" + body.substr(100, 10) + "\r\n") !=
          std::string::npos);
    CHECK(multi->body.find("/0\r\n") == std::string::npos);

    // Overlapping ranges are coalesced into one: no amplification.
    auto overlap = c.Get(url, {{"Range", "bytes=0-99,50-149,10-20"}});
    REQUIRE(overlap);
    CHECK(overlap->status == 206);
    CHECK(overlap->get_header_value("Content-Range") == "bytes 0-149/" + slen);
    CHECK(overlap->body == body.substr(0, 150));

    // 390 one-byte ranges: over --max-ranges, the header is ignored (one body, 200).
    std::string many = "bytes=";
    for (int i = 0; i < 390; ++i) many += (i ? "," : "") + std::to_string(i * 10) + "-" + std::to_string(i * 10);
    auto lots = c.Get(url, {{"Range", many}});
    REQUIRE(lots);
    CHECK(lots->status == 200);
    CHECK(lots->body == body);
}

TEST_CASE("hostile: frames?format=pc2 streams in bounded memory, glb is capped") {
    Fixture fx;
    // Under ASan, freed blocks wait in a quarantine (256 MB by default) before reuse, so a body
    // streamed in pieces would raise RSS by that much: a small one keeps the bound meaningful.
    const char* asan = std::getenv("ASAN_OPTIONS");
    const std::string asan_options =
        "ASAN_OPTIONS=" + std::string(asan ? asan : "") + (asan && *asan ? ":" : "") + "quarantine_size_mb=8";
    Motexd d(fx.lib, {}, {asan_options});
    auto c = d.client();
    auto tex = MotionTexture::open((fx.lib / "flag.mtex").string());
    const uint64_t v = tex->vertex_count();

    auto small = c.Get("/v1/textures/flag/frames?n=20&format=pc2&seed=3");
    REQUIRE(small);
    REQUIRE(small->status == 200);
    REQUIRE(small->body.size() == 32 + 20 * v * 12);
    CHECK(small->body.compare(0, 12, std::string("POINTCACHE2\0", 12)) == 0);
    int32_t samples = 0;
    std::memcpy(&samples, small->body.data() + 28, 4);
    CHECK(samples == 20);
    {   // The bytes pc2_bytes() gives for what a local Player plays with the same seed.
        Player player(tex, std::make_shared<MorphCache>(size_t(64) << 20), uint64_t(3));
        MeshSequence seq;
        seq.vertex_count = tex->vertex_count();
        seq.frame_count = 20;
        for (int i = 0; i < 20; ++i) {
            const float* p = player.next().positions;
            seq.positions.insert(seq.positions.end(), p, p + v * 3);
        }
        auto want = pc2_bytes(seq);
        CHECK(small->body == std::string(want.begin(), want.end()));
    }
    // The same seed plays the same frames; a range is a slice of the whole.
    CHECK(c.Get("/v1/textures/flag/frames?n=20&format=pc2&seed=3")->body == small->body);
    auto part = c.Get("/v1/textures/flag/frames?n=20&format=pc2&seed=3", {{"Range", "bytes=100-5099"}});
    REQUIRE(part);
    CHECK(part->status == 206);
    CHECK(part->body == small->body.substr(100, 5000));

    const uint64_t before = peak_rss(d.pid());
    size_t got = 0;
    auto big = c.Get("/v1/textures/flag/frames?n=10000&format=pc2&seed=3", [&](const char*, size_t n) {
        got += n;
        return true;
    });
    REQUIRE(big);
    CHECK(big->status == 200);
    CHECK(got == 32 + 10000 * v * 12);
    const uint64_t after = peak_rss(d.pid());
    INFO("body " << got << " bytes, VmHWM before " << before << " after " << after);
    CHECK(after < before + (uint64_t(64) << 20));

    // A glb holds the source frames once and a few weights per frame, so 10,000 frames of the
    // flag stay small (its size grows with n by ~52 bytes a frame, not by the vertex count).
    auto glb = c.Get("/v1/textures/flag/frames?n=10000&format=glb");
    REQUIRE(glb);
    CHECK(glb->status == 200);
    CHECK(glb->body.compare(0, 4, "glTF") == 0);
    CHECK(glb->body.size() < (uint64_t(16) << 20));
    auto glb_small = c.Get("/v1/textures/flag/frames?n=10&format=glb");
    REQUIRE(glb_small);
    CHECK(glb_small->status == 200);
    CHECK(glb_small->body.compare(0, 4, "glTF") == 0);
    CHECK(glb_small->body.size() < glb->body.size());
}

TEST_CASE("hostile: frames?format=glb over --max-glb-bytes is a 413 before any work") {
    Fixture fx;
    // The 60-frame flag's basis alone (60 frames x 976 vertices x 16 bytes) is ~0.94 MB.
    Motexd d(fx.lib, {"--max-glb-bytes", "500000"});
    auto c = d.client();
    check_error(c.Get("/v1/textures/flag/frames?n=10&format=glb"), 413, "n");
    CHECK(c.Get("/v1/textures/flag/frames?n=10&format=pc2")->status == 200);
}

TEST_CASE("hostile: sessions: per-client limit, random ids, deleted texture answers 410") {
    Fixture fx;
    Motexd d(fx.lib, {"--max-sessions-per-client", "3", "--token-file", fx.token_file.string()});
    auto c = d.client();
    std::set<std::string> ids;
    for (int i = 0; i < 3; ++i) {
        auto r = c.Post("/v1/sessions", R"({"texture":"flag","seed":1})", "application/json");
        REQUIRE(r);
        REQUIRE(r->status == 201);
        std::string id = json::parse(r->body)["session"];
        CHECK(id.size() == 2 + 32);
        ids.insert(id);
    }
    CHECK(ids.size() == 3);
    check_error(c.Post("/v1/sessions", R"({"texture":"flag"})", "application/json"), 429);
    // Freeing one lets the client create another.
    const std::string sid = *ids.begin();
    REQUIRE(c.Delete(("/v1/sessions/" + sid).c_str())->status == 200);
    auto again = c.Post("/v1/sessions", R"({"texture":"flag","seed":1})", "application/json");
    REQUIRE(again);
    REQUIRE(again->status == 201);
    const std::string live = json::parse(again->body)["session"];

    REQUIRE(c.Delete("/v1/textures/flag", bearer())->status == 200);
    check_error(c.Get(("/v1/sessions/" + live + "/frames?n=3").c_str()), 410);
    auto t = c.Post(("/v1/sessions/" + live + "/transition").c_str(), R"({"to":1})", "application/json");
    REQUIRE(t);
    CHECK((t->status == 410 || t->status == 404));
    CHECK(json::parse(t->body).contains("error"));
}

TEST_CASE("hostile: DELETE after a replace ends the streams of every version") {
    Fixture fx;
    Motexd d(fx.lib, fx.auth());
    auto c = d.client();
    REQUIRE(c.Put("/v1/textures/dance", bearer(), reinterpret_cast<const char*>(demo_mtex("flag", 60, 0).data()),
                  demo_mtex("flag", 60, 0).size(), "application/octet-stream")
                ->status == 201);
    std::vector<StreamResult> results(2);
    std::atomic<int> started{0};
    auto watch = [&](int i) {
        auto cc = d.client();
        results[size_t(i)] = read_stream(cc, "/v1/textures/dance/stream?fps=30&seed=1", [&](const StreamResult& r) {
            if (r.frames().size() == 2) ++started;
            return false;
        });
    };
    std::thread a(watch, 0);
    while (started < 1) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    auto& v2 = demo_mtex("flag", 60, 1);
    REQUIRE(c.Put("/v1/textures/dance", bearer(), reinterpret_cast<const char*>(v2.data()), v2.size(),
                  "application/octet-stream")
                ->status == 200);
    std::thread b(watch, 1);
    while (started < 2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    REQUIRE(c.Delete("/v1/textures/dance", bearer())->status == 200);
    a.join();
    b.join();
    for (auto& r : results) CHECK(r.end()["reason"] == "texture_removed");
    CHECK(results[0].hello()["version"] != results[1].hello()["version"]);
}

TEST_CASE("hostile: concurrent PUTs of one new id: exactly one 201, the others 200") {
    Fixture fx;
    Motexd d(fx.lib, fx.auth());
    auto& bytes = demo_mtex("flag", 60, 0);
    std::vector<int> status(6);
    std::vector<std::thread> ts;
    for (size_t i = 0; i < status.size(); ++i)
        ts.emplace_back([&, i] {
            auto c = d.client();
            auto r = c.Put("/v1/textures/race", bearer(), reinterpret_cast<const char*>(bytes.data()), bytes.size(),
                           "application/octet-stream");
            status[i] = r ? r->status : -1;
        });
    for (auto& t : ts) t.join();
    CHECK(std::count(status.begin(), status.end(), 201) == 1);
    CHECK(std::count(status.begin(), status.end(), 200) == int(status.size()) - 1);
}

TEST_CASE("hostile: static files: NUL refused, symlinks out of the web root not followed") {
    Fixture fx;
    fs::path web = fx.dir / "web";
    fs::create_directories(web);
    std::ofstream(web / "index.html") << "<html>viewer</html>";
    std::ofstream(fx.dir / "secret.txt") << "top secret";
    fs::create_symlink(fx.dir / "secret.txt", web / "leak.txt");
    fs::create_symlink(fx.dir / "", web / "up");
    std::ofstream(web / "ok.js") << "1";
    Motexd d(fx.lib, {"--web-root", web.string()});
    auto c = d.client();
    CHECK(c.Get("/")->body == "<html>viewer</html>");
    CHECK(c.Get("/ok.js")->status == 200);
    check_error(c.Get("/leak.txt"), 404);
    check_error(c.Get("/up/secret.txt"), 404);
    RawConn conn(d.port());
    conn.send("GET /ok.js%00.html HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    auto r = parse_raw(conn.read_all());
    CHECK(r.status == 400);
    CHECK(r.body.find("secret") == std::string::npos);
}

TEST_CASE("hostile: stale upload leftovers are removed at start") {
    Fixture fx;
    write_bytes(fx.lib / "flag.mtex.tmp-AbC123", {1, 2, 3});
    pid_t dead = ::fork();
    if (dead == 0) ::_exit(0);
    ::waitpid(dead, nullptr, 0);
    fs::path stale = fs::temp_directory_path() / ("motexd-upload-" + std::to_string(dead) + "-feedface");
    fs::create_directories(stale / "frames");
    fs::path alive = fs::temp_directory_path() / ("motexd-upload-" + std::to_string(::getpid()) + "-cafe");
    fs::create_directories(alive);
    Motexd d(fx.lib);
    CHECK(!fs::exists(fx.lib / "flag.mtex.tmp-AbC123"));
    CHECK(!fs::exists(stale));
    CHECK(fs::exists(alive));   // a live process's folder is not ours to remove
    fs::remove_all(alive);
}

TEST_CASE("hostile: a slowloris of exactly --threads connections does not stop /healthz") {
    Fixture fx;
    Motexd d(fx.lib, {"--threads", "8"});
    std::vector<std::unique_ptr<RawConn>> slow;
    for (int i = 0; i < 8; ++i) {
        slow.push_back(std::make_unique<RawConn>(d.port()));
        slow.back()->send("GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: ");
    }
    std::atomic<bool> stop{false};
    std::thread drip([&] {
        while (!stop) {
            for (auto& s : slow) s->send("a");
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    httplib::Client c("127.0.0.1", d.port());
    c.set_read_timeout(8);
    auto r = c.Get("/healthz");
    stop = true;
    drip.join();
    REQUIRE(r);
    CHECK(r->status == 200);
}

TEST_CASE("hostile: without a seed, each request draws one and reports it") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto a = read_stream(c, "/v1/textures/flag/frames?n=20");
    auto b = read_stream(c, "/v1/textures/flag/frames?n=20");
    REQUIRE(a.status == 200);
    const std::string sa = a.hello()["seed"], sb = b.hello()["seed"];
    CHECK(sa != sb);
    CHECK(sa != "0");
    auto it = a.headers.find("X-Motex-Seed");
    REQUIRE(it != a.headers.end());
    CHECK(it->second == sa);
    // Reproducible: the reported seed replays the run.
    auto replay = read_stream(c, "/v1/textures/flag/frames?n=20&seed=" + sa);
    CHECK(frame_list(replay) == frame_list(a));
    auto s1 = c.Post("/v1/sessions", R"({"texture":"flag"})", "application/json");
    auto s2 = c.Post("/v1/sessions", R"({"texture":"flag"})", "application/json");
    REQUIRE(s1);
    REQUIRE(s2);
    CHECK(json::parse(s1->body)["seed"] != json::parse(s2->body)["seed"]);
    CHECK(s1->get_header_value("X-Motex-Seed") == json::parse(s1->body)["seed"]);
}

TEST_CASE("hostile: pipelined requests and bodies survive the head rewrite") {
    Fixture fx;
    Motexd d(fx.lib);
    RawConn conn(d.port());
    const std::string body = R"({"texture":"flag","seed":4})";
    // A POST with a body, a chunked POST and a GET in one write; the last one closes.
    conn.send("POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
              std::to_string(body.size()) + "\r\n\r\n" + body +
              "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
              "Transfer-Encoding: chunked\r\n\r\n" +
              "5\r\n{\"tex\r\n" + "16\r\nture\":\"flag\",\"seed\":5}\r\n0\r\n\r\n" +
              "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    std::string raw = conn.read_all();
    size_t created = 0;
    for (size_t p = raw.find("HTTP/1.1 201"); p != std::string::npos; p = raw.find("HTTP/1.1 201", p + 1)) ++created;
    CHECK(created == 2);
    CHECK(raw.find("\"seed\":\"4\"") != std::string::npos);
    CHECK(raw.find("\"seed\":\"5\"") != std::string::npos);
    CHECK(raw.find("{\"status\":\"ok\"}") != std::string::npos);
}
