// motexd against hostile uploads and cursors (core-side limits): a .glb whose buffer names /etc/passwd, an
// animation too long for the upload limits, cursors from a replica with another key.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <thread>

#include "tests/hostile_gltf.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;
using json = nlohmann::json;

namespace {

const std::string kToken = "hostile-token";

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-hostile", kToken) {}
    std::vector<std::string> args(std::vector<std::string> more = {}) const { return auth(std::move(more)); }
};

httplib::Headers bearer() { return {{"Authorization", "Bearer " + kToken}}; }

std::string str(const std::vector<uint8_t>& b) { return std::string(b.begin(), b.end()); }

json upload_and_wait(httplib::Client& c, const std::string& id, const std::vector<uint8_t>& glb) {
    auto up = c.Put(("/v1/textures/" + id).c_str(), bearer(), str(glb), "model/gltf-binary");
    REQUIRE(up);
    INFO(up->body);
    REQUIRE(up->status == 202);
    const std::string job = json::parse(up->body)["id"];
    json j;
    for (int i = 0; i < 1200; ++i) {
        j = json_of(c.Get(("/v1/jobs/" + job).c_str()));
        if (j["state"] == "done" || j["state"] == "failed") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return j;
}

}   // namespace

TEST_CASE("server hostile: a .glb whose buffer uri names /etc/passwd fails without leaking anything") {
    Fixture fx;
    Motexd d(fx.lib, fx.args());
    auto c = d.client();
    const auto passwd_size = std::to_string(fs::file_size("/etc/passwd"));
    for (const std::string uri : {"../../../../etc/passwd", "/etc/passwd", "../../../../../../../../etc/passwd"}) {
        INFO(uri);
        const json job = upload_and_wait(c, "stolen", CraftedGltf().external_buffer(uri, 36).glb());
        INFO(job.dump());
        CHECK(job["state"] == "failed");
        const std::string error = job["error"].is_string() ? job["error"].get<std::string>() : job["error"].dump();
        CHECK_THAT(error, Catch::Contains("outside the glTF's folder"));
        CHECK_THAT(error, !Catch::Contains(passwd_size));   // the size let a second upload fit the file exactly
        CHECK_THAT(error, !Catch::Contains("passwd"));
        CHECK_THAT(error, !Catch::Contains("/tmp"));   // nor where the upload was unpacked
    }
    check_error(c.Get("/v1/textures/stolen"), 404);
}

TEST_CASE("server hostile: upload build limits are flags, a 1000 s glTF fails the job before sampling") {
    Fixture fx;
    Motexd d(fx.lib, fx.args({"--max-upload-seconds", "100"}));
    auto c = d.client();
    const json long_job = upload_and_wait(c, "long", CraftedGltf({0.0f, 1000.0f}).glb());
    INFO(long_job.dump());
    CHECK(long_job["state"] == "failed");
    CHECK_THAT(long_job["error"].dump(), Catch::Contains("more than the limit of 100 s"));
    // Within the limits the same file builds.
    const json ok_job = upload_and_wait(c, "short", CraftedGltf({0.0f, 2.0f}).glb());
    INFO(ok_job.dump());
    CHECK(ok_job["state"] == "done");
}

TEST_CASE("server hostile: cursors resume on replicas sharing the key file, and only there") {
    Fixture fx;
    const fs::path key_a = fx.dir / "key-a", key_b = fx.dir / "key-b";
    std::ofstream(key_a) << "replica key A: 0123456789abcdef\n";
    std::ofstream(key_b) << "replica key B: 0123456789abcdef\n";
    Motexd a1(fx.lib, {"--cursor-key-file", key_a.string()});
    Motexd a2(fx.lib, {"--cursor-key-file", key_a.string()});
    Motexd b(fx.lib, {"--cursor-key-file", key_b.string()});
    Motexd random_key(fx.lib, {"--cursor-key-file", ""});   // empty: like no flag, a random key
    auto c1 = a1.client();
    auto r = c1.Get("/v1/textures/flag/frames?n=30&seed=7");
    REQUIRE(r);
    REQUIRE(r->status == 200);
    const std::string cursor = r->get_header_value("X-Motex-Cursor");
    REQUIRE(!cursor.empty());
    const std::string next = "/v1/textures/flag/frames?n=5&cursor=" + cursor;
    auto c2 = a2.client();
    auto same_key = c2.Get(next.c_str());
    REQUIRE(same_key);
    CHECK(same_key->status == 200);
    auto cb = b.client();
    check_error(cb.Get(next.c_str()), 400, "cursor");
    auto cr = random_key.client();
    check_error(cr.Get(next.c_str()), 400, "cursor");
    CHECK_THAT(random_key.log(), Catch::Contains("cursors will not resume on other replicas"));
    // A missing or short key file stops motexd at start.
    std::ofstream(fx.dir / "short") << "short\n";
    auto rr = run(binary("motexd").string() + " --library " + fx.lib.string() + " --port 0 --cursor-key-file " +
                  (fx.dir / "short").string());
    CHECK(rr.status != 0);
    CHECK_THAT(rr.output, Catch::Contains("at least 16"));
}
