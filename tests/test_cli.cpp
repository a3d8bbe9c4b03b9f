// End-to-end: the `motex` binary on demo data and on bad input.
#include <catch2/catch.hpp>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <nlohmann/json.hpp>

#include "core/io/gltf_morph.h"
#include "core/io/pc2.h"
#include "core/runtime/motion_texture.h"
#include "tests/server_harness.h"
#include "tests/test_support.h"

using namespace motex;
namespace fs = std::filesystem;

namespace {
std::string motex_cmd() { return test::binary("motex").string(); }
}   // namespace

TEST_CASE("motex demo -> build -> info -> synth -> analyze -> plot") {
    test::TempDir tmp("cli");
    const std::string m = motex_cmd();
    auto r = test::run(m + " demo flag -o " + (tmp / "flag").string() + " --frames 80");
    REQUIRE(r.status == 0);
    REQUIRE(fs::exists(tmp / "flag"));
    const std::string topo = (tmp / "flag" / "frame_00001.obj").string();
    REQUIRE(fs::exists(topo));

    r = test::run(m + " build " + (tmp / "flag").string() + " -o " + (tmp / "flag.mtex").string() + " --threads 2");
    INFO(r.output);
    REQUIRE(r.status == 0);
    auto tex = MotionTexture::open((tmp / "flag.mtex").string());
    CHECK(tex->frame_count() == 80);

    r = test::run(m + " info " + (tmp / "flag.mtex").string() + " --json");
    REQUIRE(r.status == 0);
    auto info = nlohmann::json::parse(r.output);
    CHECK(info["frames"] == 80);
    CHECK(info["version"] == tex->version());
    r = test::run(m + " info " + (tmp / "flag.mtex").string());
    CHECK(r.status == 0);
    CHECK(r.output.find("transitions") != std::string::npos);

    // The same seed gives the same file; PC2 and GLB hold N frames.
    for (const char* ext : {"a.pc2", "b.pc2"})
        REQUIRE(test::run(m + " synth " + (tmp / "flag.mtex").string() + " --frames 300 --seed 9 -o " +
                          (tmp / ext).string())
                    .status == 0);
    CHECK(test::read_text(tmp / "a.pc2") == test::read_text(tmp / "b.pc2"));
    CHECK(read_pc2((tmp / "a.pc2").string(), topo, 30).frame_count == 300);
    REQUIRE(
        test::run(m + " synth " + (tmp / "flag.mtex").string() + " --frames 50 --seed 9 -o " + (tmp / "c.glb").string())
            .status == 0);
    CHECK(read_gltf_morph((tmp / "c.glb").string(), 30).frame_count >= 50);
    if (fs::exists(::motex::test::source_dir() / "tests" / "node" / "node_modules" / "gltf-validator")) {
        const fs::path script = ::motex::test::source_dir() / "tests" / "gltf_validate.mjs";
        auto v = test::run("node '" + script.string() + "' '" + (tmp / "c.glb").string() + "'");
        INFO(v.output);
        CHECK(v.status == 0);   // 0 errors from the Khronos glTF-Validator
    } else {
        WARN("glTF-Validator not installed (tests/node): synthesized GLB not validated");
    }
    REQUIRE(
        test::run(m + " synth " + (tmp / "flag.mtex").string() + " --frames 5 --seed 9 -o " + (tmp / "objs").string())
            .status == 0);
    CHECK(std::distance(fs::directory_iterator(tmp / "objs"), fs::directory_iterator()) == 5);

    // A cursor continues exactly: 100 + 200 frames == 300 frames.
    r = test::run(m + " synth " + (tmp / "flag.mtex").string() + " --frames 100 --seed 9 --print-cursor -o " +
                  (tmp / "p1.pc2").string());
    REQUIRE(r.status == 0);
    std::string cursor = r.output.substr(0, r.output.find_first_of("\r\n"));
    REQUIRE(test::run(m + " synth " + (tmp / "flag.mtex").string() + " --frames 200 --cursor " + cursor + " -o " +
                      (tmp / "p2.pc2").string())
                .status == 0);
    auto whole = read_pc2((tmp / "a.pc2").string(), topo, 30);
    auto p1 = read_pc2((tmp / "p1.pc2").string(), topo, 30), p2 = read_pc2((tmp / "p2.pc2").string(), topo, 30);
    std::vector<float> joined = p1.positions;
    joined.insert(joined.end(), p2.positions.begin(), p2.positions.end());
    CHECK(joined == whole.positions);

    r = test::run(m + " analyze " + (tmp / "flag.mtex").string() + " --frames 500 --seed 1,2 --json");
    REQUIRE(r.status == 0);
    auto a = nlohmann::json::parse(r.output);
    CHECK(a["runs"].size() == 2);
    CHECK(a["runs"][0]["accel"]["ratio"].get<double>() <= 1.5);

    REQUIRE(test::run(m + " plot " + (tmp / "flag.mtex").string() + " -o " + (tmp / "cost.png").string()).status == 0);
    CHECK(test::read_text(tmp / "cost.png").substr(1, 3) == "PNG");
}

TEST_CASE("motex reports bad input with the file and line, and never crashes") {
    test::TempDir tmp("cli-bad");
    const std::string m = motex_cmd();
    fs::create_directories(tmp / "frames");
    std::ofstream(tmp / "frames" / "1.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::ofstream(tmp / "frames" / "2.obj") << "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n";
    auto r = test::run(m + " build " + (tmp / "frames").string() + " -o " + (tmp / "x.mtex").string());
    CHECK(r.status == 1);
    CHECK(r.output.find("2.obj") != std::string::npos);
    CHECK(r.output.find("line 3") != std::string::npos);
    CHECK_FALSE(fs::exists(tmp / "x.mtex"));

    std::ofstream(tmp / "junk.mtex") << "MOTEXTEX but not really";
    r = test::run(m + " info " + (tmp / "junk.mtex").string());
    CHECK(r.status == 1);
    CHECK(r.output.find("junk.mtex") != std::string::npos);

    r = test::run(m + " synth " + (tmp / "junk.mtex").string() + " --frames 0 -o x.pc2");
    CHECK(r.status != 0);
    r = test::run(m + " build " + (tmp / "missing").string() + " -o " + (tmp / "x.mtex").string());
    CHECK(r.status == 1);
    CHECK(r.output.find("missing") != std::string::npos);
    // An output folder that does not exist is reported before the build, not after.
    std::ofstream(tmp / "frames" / "2.obj", std::ios::trunc) << "v 0 0 0\nv 1 0 0\nv 0 1 0.5\nf 1 2 3\n";
    r = test::run(m + " build " + (tmp / "frames").string() + " -o " + (tmp / "nowhere" / "x.mtex").string());
    CHECK(r.status == 2);   // a command-line error (exit codes: next test)
    CHECK(r.output.find("nowhere does not exist") != std::string::npos);
    CHECK(r.output.find("cost matrix") == std::string::npos);
}

TEST_CASE("motex exit codes: 0 for --help, 2 for a rejected command line, 1 for bad input") {
    test::TempDir tmp("cli-exit");
    const std::string m = motex_cmd();
    CHECK(test::run(m + " --help").status == 0);
    CHECK(test::run(m + " synth --help").status == 0);
    auto v = test::run(m + " --version");
    CHECK(v.status == 0);
    CHECK(std::regex_search(v.output, std::regex("^motex [0-9]+\\.[0-9]+\\.[0-9]+")));   // CMake's version
    auto r = test::run(m + " --no-such-flag");
    CHECK(r.status == 2);                                                    // CLI11 would exit 109
    CHECK(test::run(m).status == 2);                                         // no subcommand
    CHECK(test::run(m + " synth x.mtex -o x.pc2").status == 2);              // --frames missing (106)
    CHECK(test::run(m + " synth x.mtex --frames 0 -o x.pc2").status == 2);   // out of range (105)
    CHECK(test::run(m + " analyze x.mtex --seed -1").status != 0);
    r = test::run(m + " info " + (tmp / "missing.mtex").string());
    CHECK(r.status == 1);   // bad input: the file
    CHECK(r.output.find("missing.mtex") != std::string::npos);
}

TEST_CASE("motex: an unsupported output extension is an error listing the supported ones before any work") {
    test::TempDir tmp("cli-ext");
    const std::string m = motex_cmd();
    REQUIRE(test::run(m + " demo tree -o " + (tmp / "tree").string() + " --frames 20").status == 0);
    REQUIRE(test::run(m + " build " + (tmp / "tree").string() + " -o " + (tmp / "t.mtex").string() + " -q").status ==
            0);
    const std::string tex = (tmp / "t.mtex").string();
    for (const char* ext : {"out.fbx", "out.abc", "out.obj", "out.gltf", "OUT.FBX"}) {
        INFO(ext);
        const fs::path out = tmp / ext;
        for (const std::string& cmd :
             {m + " synth " + tex + " --frames 5 -o " + out.string(), m + " demo flag -o " + out.string(),
              m + " fetch http://127.0.0.1:9/v1/textures/t --frames 5 -o " + out.string()}) {
            auto r = test::run(cmd);
            INFO(cmd << "\n" << r.output);
            CHECK(r.status == 2);
            CHECK(r.output.find("unsupported output extension") != std::string::npos);
            CHECK(r.output.find(".pc2, .glb") != std::string::npos);
            CHECK_FALSE(fs::exists(out));
        }
    }
    auto r = test::run(m + " plot " + tex + " -o " + (tmp / "cost.jpg").string());
    CHECK(r.status == 2);
    CHECK(r.output.find("supported: .png") != std::string::npos);
    CHECK_FALSE(fs::exists(tmp / "cost.jpg"));
    r = test::run(m + " build " + (tmp / "tree").string() + " -o " + (tmp / "t.bin").string());
    CHECK(r.status == 2);
    CHECK(r.output.find("supported: .mtex") != std::string::npos);
    CHECK(r.output.find("cost matrix") == std::string::npos);   // failed before building
    // A trailing slash makes a folder of OBJ frames even when the name has a dot.
    r = test::run(m + " synth " + tex + " --frames 3 -o " + (tmp / "out.v2").string() + "/");
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(fs::is_directory(tmp / "out.v2"));
    CHECK(std::distance(fs::directory_iterator(tmp / "out.v2"), fs::directory_iterator()) == 3);
    // So does an existing folder.
    CHECK(test::run(m + " synth " + tex + " --frames 2 -o " + (tmp / "out.v2").string()).status == 0);
}

TEST_CASE("motex synth / analyze / fetch draw a progress bar on a terminal only, -q silences it") {
    const fs::path script = "/usr/bin/script";   // util-linux: runs a command on a pseudo-terminal
    if (!fs::exists(script)) test::skip_missing(script);
    test::TempDir tmp("cli-progress");
    const std::string m = motex_cmd();
    auto on_tty = [&](const std::string& cmd) {
        return test::run(script.string() + " -qec \"" + cmd + "\" /dev/null");
    };
    fs::create_directories(tmp / "lib");
    test::write_bytes(tmp / "lib" / "flag.mtex", test::demo_mtex("flag", 60));
    const std::string tex = (tmp / "lib" / "flag.mtex").string();

    auto r = on_tty(m + " synth " + tex + " --frames 3000 -o " + (tmp / "a.pc2").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("synth") != std::string::npos);
    CHECK(r.output.find("#] 100.0%") != std::string::npos);
    r = on_tty(m + " synth " + tex + " --frames 3000 -q -o " + (tmp / "a.pc2").string());
    CHECK(r.status == 0);
    CHECK(r.output.find("#]") == std::string::npos);
    r = test::run(m + " synth " + tex + " --frames 3000 -o " + (tmp / "a.pc2").string());   // stderr not a terminal
    CHECK(r.status == 0);
    CHECK(r.output.empty());

    r = on_tty(m + " analyze " + tex + " --frames 600 --seed 1,2");
    CHECK(r.status == 0);
    CHECK(r.output.find("seed 2") != std::string::npos);
    CHECK(r.output.find("#] 100.0%") != std::string::npos);
    r = on_tty(m + " analyze " + tex + " --frames 600 -q");
    CHECK(r.output.find("#]") == std::string::npos);

    test::Motexd d(tmp / "lib");
    const std::string url = "http://127.0.0.1:" + std::to_string(d.port()) + "/v1/textures/flag";
    r = on_tty(m + " fetch " + url + " --frames 500 -o " + (tmp / "f.pc2").string());
    CHECK(r.status == 0);
    CHECK(r.output.find("fetch") != std::string::npos);
    CHECK(r.output.find("#] 100.0%") != std::string::npos);
    r = test::run(m + " fetch " + url + " --frames 500 -o " + (tmp / "f.pc2").string());
    CHECK(r.status == 0);
    CHECK(r.output.find('\r') == std::string::npos);   // no bar redraws into a log
    CHECK(r.output.find("#]") == std::string::npos);
}
