// Hostile input files for the loaders, each generated here, tiny: glTF buffers naming files
// outside their folder, sizes that would allocate gigabytes, numbers that overflow
// conversions, OBJ indices that wrap. Every one must be an InputError before the allocation.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/format/error.h"
#include "core/io/gltf_morph.h"
#include "core/io/load_animation.h"
#include "core/io/obj_sequence.h"
#include "tests/hostile_gltf.h"
#include "tests/test_support.h"

using namespace motex;
using motex::test::CraftedGltf;
namespace fs = std::filesystem;

namespace {

void write_file(const fs::path& p, const std::vector<uint8_t>& b) {
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

// The InputError `f` throws (fails the test when it throws nothing).
template <class F>
InputError input_error(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e;
    }
    FAIL("no InputError");
    return InputError("", "", "");
}

std::string load_message(const fs::path& p, const LoadLimits& limits = {}) {
    LoadOptions o;
    o.limits = limits;
    return input_error([&] { load_animation(p.string(), o); }).what();
}

LoadLimits server_limits() {   // motexd's defaults for uploads
    LoadLimits l;
    l.max_frames = 5000;
    l.max_vertices = 1000000;
    l.max_seconds = 600;
    l.max_output_bytes = uint64_t(1) << 30;
    return l;
}

}   // namespace

TEST_CASE("hostile glTF: a crafted file loads as expected before it is edited", "[io]") {
    test::TempDir tmp("io-hostile");
    write_file(tmp / "ok.glb", CraftedGltf().glb());
    const MeshSequence seq = load_animation((tmp / "ok.glb").string(), {});
    CHECK(seq.vertex_count == 3);
    CHECK(seq.frame_count == 31);
}

TEST_CASE("hostile glTF: a buffer uri may only name a file inside the glTF's folder", "[io]") {
    test::TempDir tmp("io-hostile");
    fs::create_directories(tmp / "upload");
    // The exfiltration of issue 10: /etc/passwd's bytes as vertex positions.
    SECTION("../../../../etc/passwd") {
        write_file(tmp / "upload" / "a.glb", CraftedGltf().external_buffer("../../../../etc/passwd", 36).glb());
        const std::string msg = load_message(tmp / "upload" / "a.glb");
        CHECK_THAT(msg, Catch::Contains("outside the glTF's folder"));
        CHECK_THAT(msg, !Catch::Contains("passwd"));   // nothing about the file: not its name, not its size
        CHECK_THAT(msg, !Catch::Contains("Bytes"));
    }
    SECTION("an absolute path") {
        write_file(tmp / "upload" / "a.glb", CraftedGltf().external_buffer("/etc/passwd", 36).glb());
        CHECK_THAT(load_message(tmp / "upload" / "a.glb"), Catch::Contains("outside the glTF's folder"));
    }
    SECTION("a sibling folder through ..") {
        write_file(tmp / "secret.bin", std::vector<uint8_t>(36, 1));
        write_file(tmp / "upload" / "a.glb", CraftedGltf().external_buffer("../secret.bin", 36).glb());
        CHECK_THAT(load_message(tmp / "upload" / "a.glb"), Catch::Contains("outside the glTF's folder"));
    }
    SECTION("a symlink inside the folder pointing out of it") {
        fs::create_symlink("/etc/passwd", tmp / "upload" / "data.bin");
        write_file(tmp / "upload" / "a.glb", CraftedGltf().external_buffer("data.bin", 36).glb());
        CHECK_THAT(load_message(tmp / "upload" / "a.glb"), Catch::Contains("outside the glTF's folder"));
    }
    SECTION("bytes in memory with no folder read no file at all") {
        write_file(tmp / "upload" / "data.bin", std::vector<uint8_t>(36, 0));
        const auto glb = CraftedGltf().external_buffer("data.bin", 36).glb();
        CHECK_THAT(input_error([&] { read_gltf_morph_bytes(glb, "mem.glb", "", 30); }).what(),
                   Catch::Contains("outside the glTF's folder"));
    }
}

TEST_CASE("hostile glTF: a missing file next to the glTF is reported as missing", "[io]") {
    test::TempDir tmp("io-hostile");
    write_file(tmp / "a.glb", CraftedGltf().external_buffer("missing.bin", 36).glb());
    const std::string msg = load_message(tmp / "a.glb");
    CHECK_THAT(msg, Catch::Contains("not found"));
    CHECK_THAT(msg, !Catch::Contains("outside"));
}

TEST_CASE("hostile glTF: files next to the glTF and data: URIs still load", "[io]") {
    test::TempDir tmp("io-hostile");
    CraftedGltf g;
    write_file(tmp / "data.bin", std::vector<uint8_t>(36, 0));   // zero target: a static triangle
    g.external_buffer("data.bin", 36);
    write_file(tmp / "a.glb", g.glb());
    CHECK(load_animation((tmp / "a.glb").string(), {}).vertex_count == 3);
    // The same through a data: URI (36 zero bytes in base64).
    CraftedGltf d;
    d.external_buffer("data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA", 36);
    CHECK(read_gltf_morph_bytes(d.glb(), "mem.glb", "", 30).vertex_count == 3);
}

TEST_CASE("hostile glTF: sizes are bounded before allocating", "[io]") {
    test::TempDir tmp("io-hostile");
    const fs::path p = tmp / "a.glb";
    SECTION("last key at 1000 s (a 3.5 GB build of a 1.3 KB file)") {
        write_file(p, CraftedGltf({0.0f, 1000.0f}).glb());
        CHECK_THAT(load_message(p, server_limits()), Catch::Contains("lasts 1000 s, more than the limit of 600 s"));
    }
    SECTION("key time 3e38 (a double -> size_t overflow)") {
        write_file(p, CraftedGltf({0.0f, 3e38f}).glb());
        CHECK_THAT(load_message(p), Catch::Contains("more than the limit of 3600 s"));
    }
    SECTION("negative key time") {
        write_file(p, CraftedGltf({-5.0f, 1.0f}).glb());
        CHECK_THAT(load_message(p), Catch::Contains("non-negative"));
    }
    SECTION("frames above the limit at a high fps") {
        write_file(p, CraftedGltf({0.0f, 500.0f}).glb());
        LoadOptions o;
        o.fps = 1000;
        o.limits = server_limits();
        CHECK_THAT(input_error([&] { load_animation(p.string(), o); }).what(), Catch::Contains("frames, more than"));
    }
    SECTION("POSITION count 1e8 without a buffer view (2.35 GB of zeros)") {
        CraftedGltf g;
        g.json["accessors"][0].erase("bufferView");
        g.json["accessors"][0]["count"] = 100000000;
        write_file(p, g.glb());
        CHECK_THAT(load_message(p), Catch::Contains("count 100000000 is above the limit"));
    }
    SECTION("POSITION count 1e8 over a 36-byte buffer view") {
        CraftedGltf g;
        g.json["accessors"][0]["count"] = 100000000;
        write_file(p, g.glb());
        const std::string msg = load_message(p, server_limits());
        CHECK_THAT(msg, Catch::Contains("above the limit") || Catch::Contains("reads past the end"));
    }
    SECTION("a key-time accessor of 1e9 zeros") {
        CraftedGltf g;
        g.json["accessors"][2].erase("bufferView");
        g.json["accessors"][2]["count"] = 1000000000;
        write_file(p, g.glb());
        CHECK_THAT(load_message(p, server_limits()), Catch::Contains("above the limit"));
    }
    SECTION("a thousand morph targets of a large mesh") {
        CraftedGltf g;
        g.json["accessors"][0].erase("bufferView");
        g.json["accessors"][0]["count"] = 900000;
        g.json["accessors"][1].erase("bufferView");
        g.json["accessors"][1]["count"] = 900000;
        auto& targets = g.json["meshes"][0]["primitives"][0]["targets"];
        const nlohmann::json first = targets[0];
        for (int i = 0; i < 1000; ++i) targets.push_back(first);
        write_file(p, g.glb());
        CHECK_THAT(load_message(p, server_limits()), Catch::Contains("morph targets"));
    }
}

TEST_CASE("hostile glTF: coordinates near 1e38 are rejected when loading, naming the vertex", "[io]") {
    test::TempDir tmp("io-hostile");
    write_file(tmp / "a.glb", CraftedGltf({0.0f, 1.0f}, 1e38f).glb());
    const auto e = input_error([&] { load_animation((tmp / "a.glb").string(), {}); });
    CHECK(e.location() == "frame 0, vertex 1");
    CHECK_THAT(e.message(), Catch::Contains("beyond +-1e15"));
}

TEST_CASE("hostile OBJ: face indices that overflow are errors with file and line", "[io]") {
    test::TempDir tmp("io-hostile");
    fs::create_directories(tmp / "frames");
    const fs::path f = tmp / "frames" / "1.obj";
    SECTION("99999999999999999999 (wrapped to a valid index)") {
        std::ofstream(f) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n";
        const auto e = input_error([&] { read_obj_sequence((tmp / "frames").string()); });
        CHECK(e.file() == f.string());
        CHECK(e.location() == "line 4");
        CHECK_THAT(e.message(), Catch::Contains("99999999999999999999 out of range"));
    }
    SECTION("2^32 + 1 (wraps to 1 in 32 bits)") {
        std::ofstream(f) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967297/1/1\n";
        CHECK(input_error([&] { read_obj_sequence((tmp / "frames").string()); }).location() == "line 4");
    }
    SECTION("index 0 and a relative index past the start") {
        std::ofstream(f) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n";
        CHECK(input_error([&] { read_obj_sequence((tmp / "frames").string()); }).location() == "line 4");
        std::ofstream(f, std::ios::trunc) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n";
        CHECK(input_error([&] { read_obj_sequence((tmp / "frames").string()); }).location() == "line 4");
    }
    SECTION("relative indices in range still work") {
        std::ofstream(f) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n";
        CHECK(read_obj_sequence((tmp / "frames").string()).triangles == std::vector<uint32_t>{0, 1, 2});
    }
}

TEST_CASE("hostile OBJ: coordinates near 1e38 are errors with file and line", "[io]") {
    test::TempDir tmp("io-hostile");
    fs::create_directories(tmp / "frames");
    std::ofstream(tmp / "frames" / "1.obj") << "v 0 0 0\nv 1e38 0 0\nv 0 1 0\nf 1 2 3\n";
    const auto e = input_error([&] { read_obj_sequence((tmp / "frames").string()); });
    CHECK(e.location() == "line 2");
    CHECK_THAT(e.message(), Catch::Contains("beyond +-1e15"));
}

namespace {
// EXT_meshopt_compression as gltfpack writes it: the target positions' view reads a fallback
// buffer that has no bytes (no uri), its extension pointing at the compressed bytes in the BIN.
CraftedGltf meshopt_gltf(bool required) {
    CraftedGltf g;
    g.json["buffers"].push_back(
        {{"byteLength", 36}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
    g.json["bufferViews"][1] = {{"buffer", 1},
                                {"byteOffset", 0},
                                {"byteLength", 36},
                                {"extensions",
                                 {{"EXT_meshopt_compression",
                                   {{"buffer", 0},
                                    {"byteOffset", 36},
                                    {"byteLength", 36},
                                    {"byteStride", 12},
                                    {"count", 3},
                                    {"mode", "ATTRIBUTES"}}}}}};
    g.json["extensionsUsed"] = {"EXT_meshopt_compression"};
    if (required) g.json["extensionsRequired"] = {"EXT_meshopt_compression"};
    return g;
}
}   // namespace

TEST_CASE("hostile glTF: a compressed GLB fails naming the extension (not the loader symptom)", "[io]") {
    test::TempDir tmp("io-hostile");
    for (bool required : {true, false}) {
        INFO("required: " << required);
        write_file(tmp / "meshopt.glb", meshopt_gltf(required).glb());
        const auto e = input_error([&] { load_animation((tmp / "meshopt.glb").string(), {}); });
        CHECK_THAT(e.what(), Catch::Contains("EXT_meshopt_compression"));
        CHECK(e.file() == (tmp / "meshopt.glb").string());
        if (required) CHECK(e.location() == "extensionsRequired");
    }
    for (const char* ext : {"KHR_draco_mesh_compression", "EXT_future_thing"}) {
        CraftedGltf g;
        g.json["extensionsUsed"] = {ext};
        g.json["extensionsRequired"] = {"KHR_mesh_quantization", ext};
        write_file(tmp / "x.glb", g.glb());
        const auto e = input_error([&] { load_animation((tmp / "x.glb").string(), {}); });
        CHECK_THAT(e.what(), Catch::Contains(std::string("unsupported required extension ") + ext));
        std::ofstream(tmp / "x.gltf") << g.json.dump();   // a .gltf: the same check
        CHECK_THAT(input_error([&] { load_animation((tmp / "x.gltf").string(), {}); }).what(), Catch::Contains(ext));
    }
    // An extension motex reads is not refused.
    CraftedGltf q;
    q.json["extensionsUsed"] = {"KHR_mesh_quantization"};
    q.json["extensionsRequired"] = {"KHR_mesh_quantization"};
    write_file(tmp / "q.glb", q.glb());
    CHECK(load_animation((tmp / "q.glb").string(), {}).vertex_count == 3);
}
