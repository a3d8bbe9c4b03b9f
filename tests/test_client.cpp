// The `motex fetch` and `motex play` clients against a real motexd.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/io/pc2.h"
#include "core/runtime/motion_texture.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;

namespace {

std::string motex_cmd() { return binary("motex").string(); }

// Largest coordinate difference, relative to the texture's bounding-box diagonal.
double max_error(const MeshSequence& a, const MeshSequence& b, double diagonal) {
    REQUIRE(a.positions.size() == b.positions.size());
    double e = 0;
    for (size_t i = 0; i < a.positions.size(); ++i) e = std::max(e, std::fabs(double(a.positions[i]) - b.positions[i]));
    return e / diagonal;
}

}   // namespace

TEST_CASE("motex fetch gets the frames motex synth makes, and continues from its cursor") {
    TempDir tmp("client");
    fs::create_directories(tmp / "lib");
    write_bytes(tmp / "lib" / "flag.mtex", demo_mtex("flag", 60));
    const std::string mtex = (tmp / "lib" / "flag.mtex").string();
    auto tex = MotionTexture::open(mtex);
    const double diagonal = tex->metadata()["stats"]["diagonal"].get<double>();
    Motexd d(tmp / "lib");
    const std::string url = "http://127.0.0.1:" + std::to_string(d.port()) + "/v1/textures/flag";

    auto r = run(motex_cmd() + " fetch " + url + " --frames 120 --seed 5 -q -o " + (tmp / "a.pc2").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    const std::string cursor = r.output.substr(0, r.output.find_first_of("\r\n"));
    REQUIRE(
        run(motex_cmd() + " fetch " + url + " --frames 80 --cursor " + cursor + " -q -o " + (tmp / "b.pc2").string())
            .status == 0);
    REQUIRE(run(motex_cmd() + " synth " + mtex + " --frames 200 --seed 5 -o " + (tmp / "ref.pc2").string()).status ==
            0);
    REQUIRE(run(motex_cmd() + " synth " + mtex + " --frames 1 --seed 5 -o " + (tmp / "topo").string()).status == 0);

    const fs::path first_obj = *fs::directory_iterator(tmp / "topo");
    auto a = read_pc2((tmp / "a.pc2").string(), first_obj.string(), 30);
    auto b = read_pc2((tmp / "b.pc2").string(), first_obj.string(), 30);
    auto ref = read_pc2((tmp / "ref.pc2").string(), first_obj.string(), 30);
    REQUIRE(a.frame_count == 120);
    REQUIRE(b.frame_count == 80);
    a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
    a.frame_count = 200;
    // Same frames, up to Draco's quantization (14 bits: about 3e-5 of the diagonal).
    CHECK(max_error(a, ref, diagonal) < 1e-4);
}

TEST_CASE("motex play reports a live stream and stops after --seconds") {
    TempDir tmp("client-play");
    fs::create_directories(tmp / "lib");
    write_bytes(tmp / "lib" / "flag.mtex", demo_mtex("flag", 60));
    Motexd d(tmp / "lib");
    const std::string url = "http://127.0.0.1:" + std::to_string(d.port()) + "/v1/textures/flag";
    auto r = run(motex_cmd() + " play " + url + " --fps 30 --seconds 2.5 --seed 3");
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(r.output.find("fps") != std::string::npos);

    r = run(motex_cmd() + " fetch http://127.0.0.1:" + std::to_string(d.port()) +
            "/v1/textures/nope --frames 5 -q -o " + (tmp / "x.pc2").string());
    CHECK(r.status != 0);
    CHECK(r.output.find("nope") != std::string::npos);
}

// fetch and play share --seed and --encoding (cli/stream_options.h): both refuse a seed on a
// session URL and an unknown encoding as a rejected command line (exit 2), before connecting.
TEST_CASE("motex fetch and play refuse --seed on a session URL and an unknown --encoding") {
    TempDir tmp("client-options");
    const std::string session = "http://127.0.0.1:1/v1/sessions/s1/stream";
    const std::string out = " -q -o " + (tmp / "x.pc2").string();
    for (const std::string& cmd : {" fetch " + session + " --frames 5" + out, " play " + session + " --seconds 1"}) {
        auto r = run(motex_cmd() + cmd + " --seed 4");
        INFO(cmd << "\n" << r.output);
        CHECK(r.status == 2);
        CHECK(r.output.find("a session has its own seed") != std::string::npos);
    }
    for (const std::string& cmd : {" fetch http://127.0.0.1:1/v1/textures/flag --frames 5" + out,
                                   std::string(" play http://127.0.0.1:1/v1/textures/flag --seconds 1")}) {
        auto r = run(motex_cmd() + cmd + " --encoding png");
        INFO(cmd << "\n" << r.output);
        CHECK(r.status == 2);
        CHECK(r.output.find("--encoding") != std::string::npos);
    }
}
