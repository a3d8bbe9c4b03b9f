// motexd write endpoints, auth, uploads, jobs, reload, and every bad-input case.
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <atomic>
#include <netinet/in.h>
#include <sys/socket.h>
#include <thread>

#include "core/runtime/cursor.h"
#include "core/io/gltf_morph.h"
#include "core/io/load_animation.h"
#include "core/runtime/motion_texture.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;
using clock_type = std::chrono::steady_clock;

namespace {

const std::string kToken = "s3cret-token";

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-api") {
        std::ofstream(token_file) << "  " << kToken << "\n";   // surrounding blanks are trimmed
    }
    std::vector<std::string> auth_args() const { return auth(); }
};

httplib::Headers bearer(const std::string& t = kToken) { return {{"Authorization", "Bearer " + t}}; }

std::string str(const std::vector<uint8_t>& b) { return std::string(b.begin(), b.end()); }

std::vector<std::string> dir_listing(const fs::path& p) {
    std::vector<std::string> out;
    for (auto& e : fs::directory_iterator(p)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
}

json wait_job(httplib::Client& c, const std::string& id) {
    auto t0 = clock_type::now();
    json j;
    while (clock_type::now() - t0 < std::chrono::seconds(60)) {
        j = json_of(c.Get(("/v1/jobs/" + id).c_str()));
        if (j["state"] == "done" || j["state"] == "failed") return j;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return j;
}

}   // namespace

TEST_CASE("api: every bad input is a JSON 4xx and changes nothing") {
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    auto tex = MotionTexture::open((fx.lib / "flag.mtex").string());

    check_error(c.Get("/v1/textures/nope"), 404);
    check_error(c.Get("/v1/textures/nope/frames?n=3"), 404);
    check_error(c.Get("/v1/textures/nope/stream"), 404);
    check_error(c.Get("/v1/textures/nope/topology"), 404);
    check_error(c.Get("/v1/sessions/nope"), 404);
    check_error(c.Get("/v1/jobs/nope"), 404);
    check_error(c.Get("/v1/nothing-here"), 404);

    for (std::string bad :
         std::vector<std::string>{"..", ".hidden", "a%2Fb", "a%00b", "sp%20ace", std::string(129, 'x')}) {
        INFO(bad);
        check_error(c.Get(("/v1/textures/" + bad).c_str()), 400, "id");
        check_error(c.Get(("/v1/textures/" + bad + "/frames?n=3").c_str()), 400, "id");
        check_error(c.Get(("/v1/textures/" + bad + "/topology").c_str()), 400, "id");
    }
    check_error(c.Get("/v1/textures/"), 400, "id");
    CHECK(c.Get(("/v1/textures/" + std::string(128, 'x')).c_str())->status == 404);

    for (std::string n : {"0", "-1", "10001", "abc", "", "1.5", "99999999999999999999"}) {
        INFO("n=" << n);
        check_error(c.Get(("/v1/textures/flag/frames?n=" + n).c_str()), 400, "n");
    }
    check_error(c.Get("/v1/textures/flag/frames"), 400, "n");
    for (std::string s : {"abc", "-1", "18446744073709551616", "1e3", " 1", ""}) {
        INFO("seed=" << s);
        check_error(c.Get(("/v1/textures/flag/frames?n=3&seed=" + s).c_str()), 400, "seed");
        check_error(c.Get(("/v1/textures/flag/stream?seed=" + s).c_str()), 400, "seed");
    }
    CHECK(c.Get("/v1/textures/flag/frames?n=3&seed=18446744073709551615")->status == 200);
    for (std::string f : {"0", "0.5", "121", "abc", "nan", "inf", "-30"}) {
        INFO("fps=" << f);
        check_error(c.Get(("/v1/textures/flag/stream?fps=" + f).c_str()), 400, "fps");
    }

    // Cursors: forged, truncated, tampered, other version.
    auto good = c.Get("/v1/textures/flag/frames?n=10&seed=1");
    std::string cursor = good->get_header_value("X-Motex-Cursor");
    REQUIRE(!cursor.empty());
    std::string tampered = cursor;
    tampered[10] = tampered[10] == 'A' ? 'B' : 'A';
    Cursor other = decode_cursor(cursor);
    other.texture ^= 1;
    Cursor wild = decode_cursor(cursor);
    wild.frame = 1000000;
    for (std::string cur : {std::string("AAAA"), std::string("!!!"), cursor.substr(0, cursor.size() / 2), tampered,
                            encode_cursor(other), encode_cursor(wild)}) {
        INFO("cursor=" << cur);
        check_error(c.Get(("/v1/textures/flag/frames?n=3&cursor=" + cur).c_str()), 400, "cursor");
        check_error(c.Get(("/v1/textures/flag/stream?cursor=" + cur).c_str()), 400, "cursor");
    }
    CHECK(c.Get(("/v1/textures/flag/frames?n=3&cursor=" + cursor).c_str())->status == 200);

    // Writes without --token-file are disabled.
    check_error(c.Put("/v1/textures/x", str(demo_mtex()), "application/octet-stream"), 403);
    check_error(c.Delete("/v1/textures/flag"), 403);
    check_error(c.Post("/v1/library/reload"), 403);

    // Still serving, nothing changed.
    CHECK(dir_listing(fx.lib) == std::vector<std::string>{"flag.mtex"});
    CHECK(json_of(c.Get("/v1/textures"))["textures"].size() == 1);
    CHECK(json_of(c.Get("/v1/textures/flag"))["version"] == tex->version());
    CHECK(c.Get("/healthz")->status == 200);
}

TEST_CASE("api: auth — missing or wrong token is 401 and nothing changes") {
    Fixture fx;
    Motexd d(fx.lib, fx.auth_args());
    auto c = d.client();
    auto before = json_of(c.Get("/v1/textures"));
    auto body = str(demo_mtex("flag", 60, 1));
    auto r = c.Put("/v1/textures/flag", body, "application/octet-stream");
    check_error(r, 401);
    CHECK(r->has_header("WWW-Authenticate"));
    check_error(c.Put("/v1/textures/flag", bearer("wrong"), body, "application/octet-stream"), 401);
    check_error(c.Put("/v1/textures/new", {{"Authorization", "Basic " + kToken}}, body, "application/octet-stream"),
                401);
    check_error(c.Delete("/v1/textures/flag", bearer("s3cret-tokeN")), 401);
    check_error(c.Post("/v1/library/reload", bearer(""), "", "application/json"), 401);
    CHECK(json_of(c.Get("/v1/textures")) == before);
    CHECK(dir_listing(fx.lib) == std::vector<std::string>{"flag.mtex"});
}

TEST_CASE("api: upload while streaming — old streams keep the old version, new requests get the new one") {
    Fixture fx;
    Motexd d(fx.lib, fx.auth_args());
    auto c = d.client();
    std::string v1 = json_of(c.Get("/v1/textures/flag"))["version"];
    // The live stream runs until the upload has landed, then 30 frames more (at most 6,000
    // frames: 100 s at 60 fps, so a slow sanitizer build still lands mid-stream).
    auto old_frames = frame_list(read_stream(c, "/v1/textures/flag/frames?n=6000&seed=4"));
    std::string old_cursor = c.Get("/v1/textures/flag/frames?n=5&seed=4")->get_header_value("X-Motex-Cursor");
    // Built before the stream starts: a build takes seconds under the sanitizers.
    const auto v2_bytes = demo_mtex("flag", 60, 1);

    std::atomic<size_t> seen{0}, seen_at_put{0};
    std::atomic<bool> put_done{false};
    StreamResult live;
    std::thread t([&] {
        auto cc = d.client();
        live = read_stream(cc, "/v1/textures/flag/stream?seed=4&fps=60", [&](const StreamResult& r) {
            seen = r.frames().size();
            return (put_done && seen >= seen_at_put + 30) || seen >= 6000;
        });
    });
    while (seen < 20) std::this_thread::sleep_for(std::chrono::milliseconds(5));

    auto put = c.Put("/v1/textures/flag", bearer(), str(v2_bytes), "application/octet-stream");
    REQUIRE(put);
    INFO(put->body);
    REQUIRE(put->status == 200);
    std::string v2 = json::parse(put->body)["version"];
    CHECK(v2 != v1);
    seen_at_put = seen.load();
    put_done = true;
    t.join();
    CHECK(seen_at_put < frame_list(live).size());   // the upload landed mid-stream

    CHECK(live.hello()["version"] == v1);
    const auto live_frames = frame_list(live);   // every frame from the old version
    REQUIRE(live_frames.size() <= old_frames.size());
    CHECK(std::equal(live_frames.begin(), live_frames.end(), old_frames.begin()));
    CHECK(json_of(c.Get("/v1/textures/flag"))["version"] == v2);
    auto fresh = read_stream(c, "/v1/textures/flag/frames?n=5&seed=4");
    CHECK(fresh.hello()["version"] == v2);
    // A cursor of the old version is refused by the new one.
    check_error(c.Get(("/v1/textures/flag/frames?n=3&cursor=" + old_cursor).c_str()), 400, "cursor");
    // The file on disk is the new one.
    CHECK(MotionTexture::open((fx.lib / "flag.mtex").string())->version() == v2);

    // New id: 201, listed.
    auto created = c.Put("/v1/textures/flag-2", bearer(), str(demo_mtex()), "application/octet-stream");
    REQUIRE(created);
    CHECK(created->status == 201);
    CHECK(json_of(c.Get("/v1/textures"))["textures"].size() == 2);
}

TEST_CASE("api: bad, oversized and cut uploads leave nothing behind") {
    Fixture fx;
    auto args = fx.auth_args();
    args.push_back("--max-upload-bytes");
    args.push_back(std::to_string(demo_mtex().size() + 10));
    Motexd d(fx.lib, args);
    auto c = d.client();
    auto listing = dir_listing(fx.lib);

    // Not a valid .mtex (truncated, then corrupted).
    auto bytes = demo_mtex();
    check_error(c.Put("/v1/textures/bad", bearer(), str(bytes).substr(0, bytes.size() / 2), "application/octet-stream"),
                400);
    auto corrupt = bytes;
    corrupt[corrupt.size() / 2] ^= 0xFF;
    check_error(c.Put("/v1/textures/bad", bearer(), str(corrupt), "application/octet-stream"), 400);
    check_error(c.Put("/v1/textures/bad", bearer(), "hello world", "application/octet-stream"), 415);
    check_error(c.Put("/v1/textures/..", bearer(), str(bytes), "application/octet-stream"), 400, "id");
    // Over the limit.
    auto big = str(bytes) + std::string(100, 'x');
    check_error(c.Put("/v1/textures/big", bearer(), big, "application/octet-stream"), 413);
    check_error(c.Put("/v1/textures/flag", bearer(), big, "application/octet-stream"), 413);

    // A connection cut mid-upload.
    {
        int s = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_port = htons(uint16_t(d.port()));
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        REQUIRE(::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
        std::string head = "PUT /v1/textures/cut HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + kToken +
            "\r\nContent-Length: " + std::to_string(bytes.size()) + "\r\n\r\n";
        ::send(s, head.data(), head.size(), MSG_NOSIGNAL);
        ::send(s, bytes.data(), bytes.size() / 3, MSG_NOSIGNAL);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        ::close(s);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    CHECK(dir_listing(fx.lib) == listing);
    CHECK(json_of(c.Get("/v1/textures"))["textures"].size() == 1);
    check_error(c.Get("/v1/textures/cut"), 404);
    CHECK(c.Get("/v1/textures/flag/frames?n=3")->status == 200);
}

TEST_CASE("api: delete ends live streams with texture_removed, reload rescans the directory") {
    Fixture fx;
    // The reload call and SIGHUP are the only triggers here: with the watcher on, it may load the
    // new files first and the call would find nothing to load (test_library tests the watcher).
    auto args = fx.auth_args();
    for (const char* a : {"--library-watch", "off", "--library-poll", "-1"}) args.push_back(a);
    Motexd d(fx.lib, args);
    auto c = d.client();
    std::atomic<bool> started{false};
    StreamResult live;
    std::thread t([&] {
        auto cc = d.client();
        live = read_stream(cc, "/v1/textures/flag/stream?fps=30", [&](const StreamResult& r) {
            started = r.frames().size() >= 3;
            return false;
        });
    });
    while (!started) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    auto del = c.Delete("/v1/textures/flag", bearer());
    REQUIRE(del);
    CHECK(del->status == 200);
    t.join();
    CHECK(live.end()["reason"] == "texture_removed");
    check_error(c.Get("/v1/textures/flag"), 404);
    check_error(c.Delete("/v1/textures/flag", bearer()), 404);
    CHECK(!fs::exists(fx.lib / "flag.mtex"));

    // Another replica wrote files into the shared directory: reload picks them up.
    write_bytes(fx.lib / "a.mtex", demo_mtex());
    write_bytes(fx.lib / "junk.mtex", {1, 2, 3});
    auto r = c.Post("/v1/library/reload", bearer(), "", "application/json");
    REQUIRE(r);
    REQUIRE(r->status == 200);
    auto j = json::parse(r->body);
    CHECK(j["loaded"] == 1);
    CHECK(j["failed"] == 1);
    CHECK(c.Get("/v1/textures/a")->status == 200);
    // SIGHUP reloads too.
    write_bytes(fx.lib / "b.mtex", demo_mtex());
    d.signal(SIGHUP);
    auto t0 = clock_type::now();
    while (c.Get("/v1/textures/b")->status != 200 && clock_type::now() - t0 < std::chrono::seconds(5))
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    CHECK(c.Get("/v1/textures/b")->status == 200);
}

TEST_CASE("api: bad files are skipped at start") {
    Fixture fx;
    write_bytes(fx.lib / "broken.mtex", {'M', 'O', 'T', 'E', 'X', 'T', 'E', 'X', 0, 0});
    write_bytes(fx.lib / ".hidden.mtex", demo_mtex());
    Motexd d(fx.lib);
    auto c = d.client();
    auto list = json_of(c.Get("/v1/textures"));
    REQUIRE(list["textures"].size() == 1);
    CHECK(list["textures"][0]["id"] == "flag");
    CHECK(d.log().find("broken.mtex") != std::string::npos);
}

TEST_CASE("api: uploads of a tar of OBJ frames and of a glb are built by jobs") {
    Fixture fx;
    Motexd d(fx.lib, fx.auth_args());
    auto c = d.client();
    MeshSequence seq = make_demo("flag", 30);
    fs::path objs = fx.dir / "objs";
    save_animation(seq, objs.string());
    fs::path tar = fx.dir / "frames.tar";
    auto rr = run("cd " + fx.dir.path.string() + " && tar -cf frames.tar objs");
    REQUIRE(rr.status == 0);
    auto tar_bytes = read_text(tar);

    auto up = c.Put("/v1/textures/from-obj", bearer(), tar_bytes, "application/x-tar");
    REQUIRE(up);
    INFO(up->body);
    REQUIRE(up->status == 202);
    auto job = json::parse(up->body);
    CHECK(job["texture"] == "from-obj");
    auto done = wait_job(c, job["id"]);
    INFO(done.dump());
    REQUIRE(done["state"] == "done");
    CHECK(done["progress"] == 1.0);
    auto t = json_of(c.Get("/v1/textures/from-obj"));
    CHECK(t["frames"] == 30);
    CHECK(t["vertices"] == seq.vertex_count);
    CHECK(fs::exists(fx.lib / "from-obj.mtex"));
    CHECK(d.metric("motexd_jobs{state=\"done\"}") == 1);

    fs::path glb = fx.dir / "anim.glb";
    write_glb(seq, glb.string());
    auto up2 = c.Put("/v1/textures/from-glb", bearer(), read_text(glb), "model/gltf-binary");
    REQUIRE(up2);
    REQUIRE(up2->status == 202);
    auto done2 = wait_job(c, json::parse(up2->body)["id"]);
    INFO(done2.dump());
    CHECK(done2["state"] == "done");
    CHECK(c.Get("/v1/textures/from-glb")->status == 200);

    // Unsafe archives are rejected before any job starts.
    std::ofstream(fx.dir / "evil.obj") << "v 0 0 0\n";
    REQUIRE(run("cd " + fx.dir.path.string() + " && tar -cf up.tar --transform 's,^,../,' evil.obj").status == 0);
    check_error(c.Put("/v1/textures/evil", bearer(), read_text(fx.dir / "up.tar"), "application/x-tar"), 400, "body");
    REQUIRE(run("cd " + fx.dir.path.string() + " && tar -cPf abs.tar " + (fx.dir / "evil.obj").string()).status == 0);
    check_error(c.Put("/v1/textures/evil", bearer(), read_text(fx.dir / "abs.tar"), "application/x-tar"), 400, "body");
    REQUIRE(run("cd " + fx.dir.path.string() + " && ln -sf evil.obj link.obj && tar -cf link.tar link.obj").status ==
            0);
    check_error(c.Put("/v1/textures/evil", bearer(), read_text(fx.dir / "link.tar"), "application/x-tar"), 400, "body");
    CHECK(!fs::exists(fx.lib / "evil.mtex"));

    // A job that fails (broken OBJ) reports the error and changes nothing.
    fs::path broken = fx.dir / "broken";
    fs::create_directories(broken);
    std::ofstream(broken / "0001.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::ofstream(broken / "0002.obj") << "v 0 0 0\nv 1 0 zzz\nf 1 2 3\n";
    REQUIRE(run("cd " + fx.dir.path.string() + " && tar -cf broken.tar broken").status == 0);
    auto up3 = c.Put("/v1/textures/broken", bearer(), read_text(fx.dir / "broken.tar"), "application/x-tar");
    REQUIRE(up3);
    REQUIRE(up3->status == 202);
    auto failed = wait_job(c, json::parse(up3->body)["id"]);
    CHECK(failed["state"] == "failed");
    CHECK(failed["error"].is_string());
    check_error(c.Get("/v1/textures/broken"), 404);
}

TEST_CASE("api: repeated frames requests come from the response cache, and a replaced texture is never served stale") {
    Fixture fx;
    Motexd d(fx.lib, fx.auth_args());
    auto c = d.client();
    const char* url = "/v1/textures/flag/frames?n=40&seed=9";
    auto first = c.Get(url);
    REQUIRE(first);
    REQUIRE(first->status == 200);
    for (int i = 0; i < 3; ++i) {   // the second request fills the cache, the third and fourth hit it
        auto again = c.Get(url);
        REQUIRE(again);
        CHECK(again->body == first->body);
        CHECK(again->get_header_value("X-Motex-Cursor") == first->get_header_value("X-Motex-Cursor"));
        CHECK(again->get_header_value("X-Motex-Next-Index") == first->get_header_value("X-Motex-Next-Index"));
        CHECK(again->get_header_value("Content-Length") == first->get_header_value("Content-Length"));
    }
    auto metrics = c.Get("/metrics");
    REQUIRE(metrics);
    CHECK(metrics->body.find("motexd_response_cache_hits_total 2") != std::string::npos);

    auto put = c.Put("/v1/textures/flag", bearer(), str(demo_mtex("flag", 60, 1)), "application/octet-stream");
    REQUIRE(put);
    REQUIRE(put->status == 200);
    std::string v2 = json::parse(put->body)["version"];
    auto fresh = read_stream(c, url);
    CHECK(fresh.hello()["version"] == v2);
    auto fresh2 = c.Get(url);
    REQUIRE(fresh2);
    CHECK(fresh2->get_header_value("X-Motex-Version") == v2);
}
