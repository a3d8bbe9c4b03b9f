// Readers and writers of source animations: OBJ folders, PC2, glTF morph animations.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "core/format/error.h"
#include "core/io/gltf_morph.h"
#include "core/io/load_animation.h"
#include "core/io/natural_sort.h"
#include "core/io/obj_sequence.h"
#include "core/io/pc2.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using namespace motex;
using motex::test::TempDir;

namespace {

// A 3 x 3 vertex grid (8 triangles) rippling over `frames` frames.
MeshSequence small_sequence(uint32_t frames) {
    MeshSequence seq;
    seq.name = "small";
    seq.vertex_count = 9;
    seq.frame_count = frames;
    seq.fps = 24;
    for (uint32_t r = 0; r < 2; ++r)
        for (uint32_t c = 0; c < 2; ++c) {
            uint32_t a = r * 3 + c;
            seq.triangles.insert(seq.triangles.end(), {a, a + 1, a + 4, a, a + 4, a + 3});
        }
    for (uint32_t f = 0; f < frames; ++f)
        for (uint32_t v = 0; v < 9; ++v)
            seq.positions.insert(seq.positions.end(),
                                 {float(v % 3) * 0.5f, float(v / 3) * 0.5f,
                                  0.1f * std::sin(0.7f * float(f) + float(v)) + 1e-3f * float(f)});
    return seq;
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

std::vector<char> read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::vector<char>& b) {
    std::ofstream(p, std::ios::binary).write(b.data(), std::streamsize(b.size()));
}

const char* kTriangleObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

// Runs `f`, which must throw InputError; returns it.
template <class F>
InputError input_error(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e;
    }
    FAIL("no InputError thrown");
    throw std::logic_error("unreachable");
}

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
    REQUIRE(a.size() == b.size());
    float d = 0;
    for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
    return d;
}

}   // namespace

// ---------------------------------------------------------------- natural sort

TEST_CASE("natural sort orders digit runs by value", "[io]") {
    std::vector<std::string> names = {"10.obj",      "2.obj",    "1.obj",   "frame_10.obj",
                                      "frame_9.obj", "0003.obj", "0001.obj"};
    natural_sort(names);
    CHECK(names ==
          std::vector<std::string>{"0001.obj", "1.obj", "2.obj", "0003.obj", "10.obj", "frame_9.obj", "frame_10.obj"});
    CHECK(natural_less("a2b", "a10a"));
    CHECK(natural_less("a", "a1"));
    CHECK_FALSE(natural_less("a1", "a1"));
    CHECK(natural_less("01", "1") != natural_less("1", "01"));   // padding ties still ordered
}

// ---------------------------------------------------------------- OBJ

TEST_CASE("OBJ sequence round trip is exact", "[io][obj]") {
    TempDir tmp("obj-roundtrip");
    const MeshSequence seq = small_sequence(12);
    write_obj_sequence(seq, (tmp / "walk").string());
    CHECK(fs::exists(tmp / "walk" / "frame_00001.obj"));
    const MeshSequence back = read_obj_sequence((tmp / "walk").string(), 24);
    CHECK(back.name == "walk");
    CHECK(back.fps == 24);
    CHECK(back.frame_count == 12);
    CHECK(back.vertex_count == 9);
    CHECK(back.triangles == seq.triangles);
    CHECK(back.positions == seq.positions);   // %.9g round-trips float32

    // Writing fewer frames into the same folder leaves no stale frames behind.
    write_obj_sequence(small_sequence(3), (tmp / "walk").string());
    CHECK(read_obj_sequence((tmp / "walk/").string()).frame_count == 3);
}

TEST_CASE("OBJ frames sort naturally and keep their own vertex order", "[io][obj]") {
    TempDir tmp("obj-order");
    for (int i : {1, 2, 10}) {
        const std::string x = std::to_string(i);
        write_text(tmp / (std::to_string(i) + ".obj"), "v " + x + " 0 0\nv 0 1 0\nv 0 0 " + x + "\nf 1 2 3\n");
    }
    const MeshSequence seq = read_obj_sequence(tmp.path.string());
    REQUIRE(seq.frame_count == 3);
    CHECK(seq.frame(0)[0] == 1);
    CHECK(seq.frame(1)[0] == 2);
    CHECK(seq.frame(2)[0] == 10);
    CHECK(seq.frame(2)[8] == 10);
    CHECK(seq.triangles == std::vector<uint32_t>{0, 1, 2});
}

TEST_CASE("OBJ polygons are triangulated", "[io][obj]") {
    TempDir tmp("obj-quad");
    write_text(tmp / "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
    const MeshSequence seq = read_obj((tmp / "quad.obj").string());
    CHECK(seq.name == "quad");
    CHECK(seq.vertex_count == 4);
    CHECK(seq.triangles.size() == 6);
}

TEST_CASE("bad OBJ folders are rejected naming the file and line", "[io][obj]") {
    TempDir tmp("obj-bad");

    SECTION("missing folder") {
        InputError e = input_error([&] { read_obj_sequence((tmp / "nope").string()); });
        CHECK(e.file() == (tmp / "nope").string());
    }
    SECTION("no .obj files") {
        write_text(tmp / "readme.txt", "hello");
        InputError e = input_error([&] { read_obj_sequence(tmp.path.string()); });
        CHECK_THAT(e.message(), Catch::Contains("no .obj"));
    }
    SECTION("vertex count differs") {
        write_text(tmp / "1.obj", kTriangleObj);
        write_text(tmp / "2.obj", std::string(kTriangleObj) + "v 5 5 5\n");
        InputError e = input_error([&] { read_obj_sequence(tmp.path.string()); });
        CHECK(e.file() == (tmp / "2.obj").string());
        CHECK_THAT(e.message(), Catch::Contains("has 4 vertices") && Catch::Contains("has 3"));
    }
    SECTION("faces differ") {
        write_text(tmp / "1.obj", kTriangleObj);
        write_text(tmp / "2.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 3 2\n");
        InputError e = input_error([&] { read_obj_sequence(tmp.path.string()); });
        CHECK(e.file() == (tmp / "2.obj").string());
        CHECK_THAT(e.message(), Catch::Contains("face 0 differs"));
    }
    SECTION("NaN coordinate") {
        write_text(tmp / "1.obj", kTriangleObj);
        write_text(tmp / "2.obj", "# frame 2\nv 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
        InputError e = input_error([&] { read_obj_sequence(tmp.path.string()); });
        CHECK(e.file() == (tmp / "2.obj").string());
        CHECK(e.location() == "line 3");
        CHECK_THAT(std::string(e.what()), Catch::Contains("2.obj:line 3: non-finite"));
    }
    SECTION("infinite and overflowing coordinates") {
        write_text(tmp / "1.obj", "v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n");
        CHECK(input_error([&] { read_obj_sequence(tmp.path.string()); }).location() == "line 2");
        write_text(tmp / "1.obj", "v 0 0 0\nv 1 0 0\nv 0 1e39 0\nf 1 2 3\n");
        CHECK(input_error([&] { read_obj_sequence(tmp.path.string()); }).location() == "line 3");
    }
    SECTION("missing coordinate") {
        write_text(tmp / "1.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n");
        InputError e = input_error([&] { read_obj_sequence(tmp.path.string()); });
        CHECK(e.location() == "line 2");
        CHECK_THAT(e.message(), Catch::Contains("expected 3 coordinates"));
    }
    SECTION("face index past the last vertex") {
        write_text(tmp / "1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n");
        InputError e = input_error([&] { read_obj_sequence(tmp.path.string()); });
        CHECK(e.location() == "line 5");
        CHECK_THAT(e.message(), Catch::Contains("out of range"));
    }
    SECTION("parse error reported by tinyobjloader") {
        write_text(tmp / "1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
        InputError e = input_error([&] { read_obj_sequence(tmp.path.string()); });
        CHECK(e.file() == (tmp / "1.obj").string());
        CHECK(e.location() == "line 4");
    }
    SECTION("the first bad frame is reported, whatever the threads did") {
        write_text(tmp / "1.obj", kTriangleObj);
        for (int i = 2; i <= 40; ++i)
            write_text(tmp / (std::to_string(i) + ".obj"), i >= 17 ? "v 0 0 0\n" : kTriangleObj);
        CHECK(input_error([&] { read_obj_sequence(tmp.path.string()); }).file() == (tmp / "17.obj").string());
    }
}

// ---------------------------------------------------------------- PC2

namespace {

// A PC2 of small_sequence(frames) and its topology OBJ in `tmp`.
struct Pc2Files {
    fs::path pc2, topology;
};
Pc2Files write_pc2_files(const TempDir& tmp, const MeshSequence& seq) {
    write_pc2(seq, (tmp / "anim.pc2").string());
    MeshSequence first = seq;
    first.frame_count = 1;
    first.positions.resize(seq.floats_per_frame());
    write_obj_sequence(first, (tmp / "topology").string());
    return {tmp / "anim.pc2", tmp / "topology" / "frame_00001.obj"};
}

}   // namespace

TEST_CASE("PC2 round trip is exact", "[io][pc2]") {
    TempDir tmp("pc2-roundtrip");
    const MeshSequence seq = small_sequence(7);
    const Pc2Files files = write_pc2_files(tmp, seq);
    CHECK(fs::file_size(files.pc2) == 32 + 7 * 9 * 12);
    const MeshSequence back = read_pc2(files.pc2.string(), files.topology.string(), 12);
    CHECK(back.name == "anim");
    CHECK(back.fps == 12);
    CHECK(back.frame_count == 7);
    CHECK(back.triangles == seq.triangles);
    CHECK(back.positions == seq.positions);
}

TEST_CASE("bad PC2 files are rejected naming the offset", "[io][pc2]") {
    TempDir tmp("pc2-bad");
    const Pc2Files files = write_pc2_files(tmp, small_sequence(5));
    const std::string pc2 = files.pc2.string(), topo = files.topology.string();
    std::vector<char> bytes = read_bytes(files.pc2);
    auto read = [&] { read_pc2(pc2, topo); };

    SECTION("missing file") {
        CHECK(input_error([&] { read_pc2((tmp / "none.pc2").string(), topo); }).file() == (tmp / "none.pc2").string());
    }
    SECTION("missing topology") {
        CHECK(input_error([&] { read_pc2(pc2, (tmp / "none.obj").string()); }).file() == (tmp / "none.obj").string());
    }
    SECTION("bad magic") {
        bytes[0] = 'X';
        write_bytes(files.pc2, bytes);
        InputError e = input_error(read);
        CHECK(e.location() == "offset 0");
        CHECK_THAT(e.message(), Catch::Contains("POINTCACHE2"));
    }
    SECTION("bad version") {
        bytes[12] = 2;
        write_bytes(files.pc2, bytes);
        CHECK(input_error(read).location() == "offset 12");
    }
    SECTION("truncated header") {
        bytes.resize(20);
        write_bytes(files.pc2, bytes);
        CHECK_THAT(input_error(read).message(), Catch::Contains("truncated header"));
    }
    SECTION("truncated data") {
        bytes.resize(bytes.size() - 10);
        write_bytes(files.pc2, bytes);
        InputError e = input_error(read);
        CHECK(e.location() == "offset " + std::to_string(bytes.size()));
        CHECK_THAT(e.message(),
                   Catch::Contains("need " + std::to_string(bytes.size() + 10) + " bytes") &&
                       Catch::Contains("file has " + std::to_string(bytes.size())));
    }
    SECTION("trailing data") {
        bytes.resize(bytes.size() + 4);
        write_bytes(files.pc2, bytes);
        CHECK_THAT(input_error(read).message(), Catch::Contains("trailing data"));
    }
    SECTION("point count differs from the topology") {
        write_text(files.topology, kTriangleObj);
        InputError e = input_error(read);
        CHECK(e.file() == pc2);
        CHECK_THAT(e.message(), Catch::Contains("9 points") && Catch::Contains("3 vertices"));
    }
    SECTION("non-finite coordinate") {
        const float nan = std::nanf("");
        std::memcpy(bytes.data() + 32 + 4 * 40, &nan, 4);
        write_bytes(files.pc2, bytes);
        InputError e = input_error(read);
        CHECK(e.location() == "offset " + std::to_string(32 + 4 * 40));
        CHECK_THAT(e.message(), Catch::Contains("frame 1"));
    }
}

// ---------------------------------------------------------------- glTF

namespace {

// A one-triangle glTF with one morph target moving every vertex by +1 in x, animated by a
// single weights sampler; `edit` adjusts the JSON before it is written. Returns its path.
fs::path write_morph_gltf(const TempDir& tmp, const std::string& interpolation, const std::vector<float>& weights,
                          const std::function<void(nlohmann::json&, std::vector<float>&)>& edit = {}) {
    std::vector<float> data = {0, 0, 0, 1, 0, 0, 0, 1, 0,      // base positions: offset 0
                               1, 0, 0, 1, 0, 0, 1, 0, 0,      // target deltas: offset 36
                               0, 1};                          // key times: offset 72
    data.insert(data.end(), weights.begin(), weights.end());   // weights: offset 80
    nlohmann::json g = {
        {"asset", {{"version", "2.0"}}},
        {"buffers", {{{"uri", "morph.bin"}, {"byteLength", 0}}}},
        {"bufferViews",
         {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 72}},
          {{"buffer", 0}, {"byteOffset", 72}, {"byteLength", 8}},
          {{"buffer", 0}, {"byteOffset", 80}, {"byteLength", weights.size() * 4}}}},
        {"accessors",
         {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
          {{"bufferView", 0}, {"byteOffset", 36}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
          {{"bufferView", 1}, {"componentType", 5126}, {"count", 2}, {"type", "SCALAR"}},
          {{"bufferView", 2}, {"componentType", 5126}, {"count", weights.size()}, {"type", "SCALAR"}}}},
        {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"targets", {{{"POSITION", 1}}}}}}}}}},
        {"nodes", {{{"mesh", 0}}}},
        {"animations",
         {{{"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}}},
           {"samplers", {{{"input", 2}, {"output", 3}, {"interpolation", interpolation}}}}}}}};
    if (edit) edit(g, data);
    g["buffers"][0]["byteLength"] = data.size() * 4;
    std::ofstream(tmp / "morph.bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size() * 4));
    std::ofstream(tmp / "morph.gltf") << g.dump(1);
    return tmp / "morph.gltf";
}

// x offset of vertex 0 in every frame.
std::vector<float> vertex0_x(const MeshSequence& seq) {
    std::vector<float> x;
    for (uint32_t f = 0; f < seq.frame_count; ++f) x.push_back(seq.frame(f)[0]);
    return x;
}

}   // namespace

TEST_CASE("glTF weight samplers interpolate as the spec says", "[io][gltf]") {
    TempDir tmp("gltf-samplers");
    SECTION("LINEAR") {
        MeshSequence seq = read_gltf_morph(write_morph_gltf(tmp, "LINEAR", {0, 1}).string(), 4);
        REQUIRE(seq.frame_count == 5);   // 0, 0.25 ... 1 inclusive
        std::vector<float> x = vertex0_x(seq);
        for (int k = 0; k < 5; ++k) CHECK(x[size_t(k)] == Approx(k / 4.0).margin(1e-6));
        CHECK(seq.triangles == std::vector<uint32_t>{0, 1, 2});   // no indices: vertices in order
    }
    SECTION("STEP") {
        std::vector<float> x = vertex0_x(read_gltf_morph(write_morph_gltf(tmp, "STEP", {0, 1}).string(), 4));
        CHECK(x == std::vector<float>{0, 0, 0, 0, 1});
    }
    SECTION("CUBICSPLINE holds in-tangent, value, out-tangent per key") {
        // p(s) = h10 * 2 + h01 * 1 + h11 * 2 = 2s^3 - 3s^2 + 2s over the 1 s interval.
        std::vector<float> x =
            vertex0_x(read_gltf_morph(write_morph_gltf(tmp, "CUBICSPLINE", {0, 0, 2, 2, 1, 0}).string(), 4));
        REQUIRE(x.size() == 5);
        for (int k = 0; k < 5; ++k) {
            const double s = k / 4.0;
            CHECK(x[size_t(k)] == Approx(2 * s * s * s - 3 * s * s + 2 * s).margin(1e-6));
        }
    }
    SECTION("explicit sample times, clamped outside the keys") {
        MeshSequence seq = read_gltf_morph(write_morph_gltf(tmp, "LINEAR", {0, 1}).string(), {-1.0, 0.1, 0.9, 5.0}, 10);
        CHECK(seq.fps == 10);
        std::vector<float> x = vertex0_x(seq);
        CHECK(x[0] == 0);
        CHECK(x[1] == Approx(0.1));
        CHECK(x[2] == Approx(0.9));
        CHECK(x[3] == 1);
    }
    SECTION("normalized integer weights") {
        auto path = write_morph_gltf(tmp, "LINEAR", {0}, [](nlohmann::json& g, std::vector<float>& data) {
            uint8_t w[4] = {0, 255, 0, 0};
            std::memcpy(&data[80 / 4], w, 4);
            g["bufferViews"][2]["byteLength"] = 2;
            g["accessors"][3] = {
                {"bufferView", 2}, {"componentType", 5121}, {"normalized", true}, {"count", 2}, {"type", "SCALAR"}};
        });
        CHECK(vertex0_x(read_gltf_morph(path.string(), 2)) == std::vector<float>{0, 0.5f, 1});
    }
    SECTION("sparse morph target") {
        auto path = write_morph_gltf(tmp, "STEP", {0, 1}, [](nlohmann::json& g, std::vector<float>& data) {
            // Only vertex 2 moves, by (0, 0, 3); indices as one u32 and values as one vec3.
            const size_t at = data.size();
            uint32_t index = 2;
            float value[3] = {0, 0, 3};
            data.push_back(0);
            std::memcpy(&data[at], &index, 4);
            data.insert(data.end(), value, value + 3);
            g["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at * 4}, {"byteLength", 4}});
            g["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at * 4 + 4}, {"byteLength", 12}});
            g["accessors"][1] = {{"componentType", 5126},
                                 {"count", 3},
                                 {"type", "VEC3"},
                                 {"sparse",
                                  {{"count", 1},
                                   {"indices", {{"bufferView", 3}, {"componentType", 5125}}},
                                   {"values", {{"bufferView", 4}}}}}};
        });
        MeshSequence seq = read_gltf_morph(path.string(), 1);
        REQUIRE(seq.frame_count == 2);
        CHECK(std::vector<float>(seq.frame(1), seq.frame(1) + 9) == std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 3});
    }
    SECTION("node world transform, parents included") {
        auto path = write_morph_gltf(tmp, "STEP", {0, 1}, [](nlohmann::json& g, std::vector<float>&) {
            g["nodes"] = {
                {{"mesh", 0}, {"scale", {2, 2, 2}}},
                {{"children", {0}}, {"translation", {0, 0, 5}}, {"rotation", {0, 0, 0.70710678, 0.70710678}}}};
        });
        MeshSequence seq = read_gltf_morph(path.string(), 1);
        // Vertex 1 (1, 0, 0) at frame 1 is (2, 0, 0) morphed: scaled 2 -> (4, 0, 0), turned 90 degrees about z -> (0, 4, 0), moved up 5.
        CHECK(seq.frame(1)[3] == Approx(0).margin(1e-5));
        CHECK(seq.frame(1)[4] == Approx(4));
        CHECK(seq.frame(1)[5] == Approx(5));
    }
}

TEST_CASE("unsupported or broken glTF is rejected", "[io][gltf]") {
    TempDir tmp("gltf-bad");
    auto broken = [&](const std::function<void(nlohmann::json&, std::vector<float>&)>& edit) {
        return input_error([&] { read_gltf_morph(write_morph_gltf(tmp, "LINEAR", {0, 1}, edit).string()); });
    };
    CHECK_THAT(
        broken([](nlohmann::json& g, std::vector<float>&) { g["meshes"][0]["primitives"][0]["mode"] = 1; }).message(),
        Catch::Contains("triangles only"));
    CHECK_THAT(broken([](nlohmann::json& g, std::vector<float>&) { g.erase("animations"); }).message(),
               Catch::Contains("no animation"));
    CHECK_THAT(broken([](nlohmann::json& g, std::vector<float>&) {
                   g["meshes"][0]["primitives"][0].erase("targets");
               }).message(),
               Catch::Contains("no mesh primitive with POSITION morph targets"));
    CHECK_THAT(broken([](nlohmann::json& g, std::vector<float>&) {
                   g["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE";
               }).message(),
               Catch::Contains("expected 2 keys x 3"));
    CHECK_THAT(broken([](nlohmann::json& g, std::vector<float>&) { g["accessors"][1]["count"] = 30; }).message(),
               Catch::Contains("past the end"));
    CHECK_THAT(broken([](nlohmann::json& g, std::vector<float>&) {
                   g["extensionsRequired"] = {"KHR_draco_mesh_compression"};
                   g["extensionsUsed"] = {"KHR_draco_mesh_compression"};
               }).message(),
               Catch::Contains("KHR_draco_mesh_compression"));
    CHECK(input_error([&] { read_gltf_morph((tmp / "none.glb").string()); }).file() == (tmp / "none.glb").string());
}

TEST_CASE("GLB written by write_glb plays back the frames", "[io][gltf]") {
    TempDir tmp("glb");
    const MeshSequence seq = small_sequence(20);
    const std::vector<uint8_t> bytes = glb_bytes(seq);
    // Container: magic, version 2, total length, JSON chunk then BIN chunk, 4-aligned.
    REQUIRE(bytes.size() > 28);
    auto u32 = [&](size_t at) {
        uint32_t v;
        std::memcpy(&v, bytes.data() + at, 4);
        return v;
    };
    CHECK(u32(0) == 0x46546C67);
    CHECK(u32(4) == 2);
    CHECK(u32(8) == bytes.size());
    const uint32_t json_len = u32(12);
    CHECK(json_len % 4 == 0);
    const nlohmann::json g = nlohmann::json::parse(bytes.begin() + 20, bytes.begin() + 20 + json_len);
    CHECK(g["asset"]["version"] == "2.0");
    CHECK(g["asset"]["generator"] == "motex");
    CHECK(g["meshes"][0]["primitives"][0]["targets"].size() == 19);
    CHECK(g["animations"][0]["samplers"][0]["interpolation"] == "LINEAR");   // core/io/gltf_weights_writer.h
    CHECK(u32(20 + json_len) == g["buffers"][0]["byteLength"]);

    write_glb(seq, (tmp / "small.glb").string());
    const MeshSequence back = read_gltf_morph((tmp / "small.glb").string(), seq.fps);
    REQUIRE(back.frame_count == seq.frame_count);
    CHECK(back.triangles == seq.triangles);
    CHECK(max_abs_diff(back.positions, seq.positions) < 1e-5f);

    SECTION("odd frame rates sample every frame") {
        MeshSequence odd = seq;
        odd.fps = 29.97f;
        write_glb(odd, (tmp / "odd.glb").string());
        const MeshSequence b = read_gltf_morph((tmp / "odd.glb").string(), odd.fps);
        REQUIRE(b.frame_count == odd.frame_count);
        CHECK(max_abs_diff(b.positions, odd.positions) < 1e-5f);
    }
}

TEST_CASE("GLB passes the Khronos glTF-Validator", "[io][gltf]") {
    // scripts/install-deps.sh installs the validator into tests/node.
    const fs::path validator = ::motex::test::source_dir() / "tests" / "node" / "node_modules" / "gltf-validator";
    if (!fs::exists(validator)) motex::test::skip_missing(validator);
    TempDir tmp("glb-validate");
    write_glb(small_sequence(30), (tmp / "small.glb").string());
    const fs::path script = ::motex::test::source_dir() / "tests" / "gltf_validate.mjs";
    const auto result = motex::test::run("node '" + script.string() + "' '" + (tmp / "small.glb").string() + "'");
    INFO(result.output);
    CHECK(result.status == 0);
}

// ---------------------------------------------------------------- load_animation / save_animation

TEST_CASE("load_animation picks the reader by input and validates", "[io]") {
    TempDir tmp("load");
    const MeshSequence seq = small_sequence(6);
    LoadOptions options;
    options.fps = 24;

    save_animation(seq, (tmp / "frames").string());
    CHECK(load_animation((tmp / "frames").string(), options).positions == seq.positions);

    save_animation(seq, (tmp / "anim.glb").string());
    CHECK(max_abs_diff(load_animation((tmp / "anim.glb").string(), options).positions, seq.positions) < 1e-5f);

    save_animation(seq, (tmp / "anim.pc2").string());
    CHECK_THAT(input_error([&] { load_animation((tmp / "anim.pc2").string(), options); }).message(),
               Catch::Contains("--topology"));
    options.topology = (tmp / "frames" / "frame_00001.obj").string();
    CHECK(load_animation((tmp / "anim.pc2").string(), options).positions == seq.positions);

    CHECK_THAT(input_error([&] { load_animation(options.topology, options); }).message(), Catch::Contains("folder"));
    write_text(tmp / "notes.txt", "x");
    CHECK_THAT(input_error([&] { load_animation((tmp / "notes.txt").string(), options); }).message(),
               Catch::Contains("unknown input type"));
    CHECK(input_error([&] { load_animation((tmp / "missing").string(), options); }).file() ==
          (tmp / "missing").string());

    // validate() runs: one frame is not an animation.
    fs::create_directories(tmp / "single");
    write_text(tmp / "single" / "1.obj", kTriangleObj);
    CHECK_THAT(input_error([&] { load_animation((tmp / "single").string(), options); }).message(),
               Catch::Contains("at least 2 frames"));

    CHECK_THROWS_AS(save_animation(seq, (tmp / "x.gltf").string()), UsageError);
}

// ---------------------------------------------------------------- shared data

TEST_CASE("shared data: horse-gallop OBJ folder", "[io][data]") {
    const auto dir = motex::test::require_shared_data("horse-gallop");
    const MeshSequence seq = load_animation(dir.string(), {});
    CHECK(seq.name == "horse-gallop");
    CHECK(seq.frame_count == 24);
    CHECK(seq.vertex_count == 8431);
    CHECK(seq.triangles.size() == 16843u * 3);
    const MeshSequence last = read_obj((dir / "0024.obj").string());
    CHECK(std::equal(last.positions.begin(), last.positions.end(), seq.frame(23)));
}

TEST_CASE("shared data: pdance sorts 1..45 naturally", "[io][data]") {
    const auto dir = motex::test::require_shared_data("pdance");
    const MeshSequence seq = read_obj_sequence(dir.string());
    CHECK(seq.frame_count == 45);
    CHECK(seq.vertex_count == 7061);
    CHECK(seq.triangles.size() == 14118u * 3);
    for (uint32_t f : {1u, 9u, 10u, 44u}) {
        const MeshSequence one = read_obj((dir / (std::to_string(f + 1) + ".obj")).string());
        CHECK(std::equal(one.positions.begin(), one.positions.end(), seq.frame(f)));
    }
}

namespace {

// The morph-sphere / morph-cube check: the glTF sampled at the times written in each baked
// OBJ frame's header ("... t=0.033333 weights=...") matches the frame.
void check_gltf_against_frames(const fs::path& root, const std::string& gltf) {
    std::vector<double> times;
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(root / "frames")) names.push_back(e.path().filename().string());
    natural_sort(names);
    for (const std::string& n : names) {
        const std::string text = motex::test::read_text(root / "frames" / n);
        const size_t at = text.find(" t=");
        REQUIRE(at != std::string::npos);
        times.push_back(std::strtod(text.c_str() + at + 3, nullptr));
    }
    const MeshSequence obj = read_obj_sequence((root / "frames").string());
    const MeshSequence seq = read_gltf_morph((root / "gltf" / gltf).string(), times, 30);
    REQUIRE(seq.frame_count == obj.frame_count);
    REQUIRE(seq.vertex_count == obj.vertex_count);
    CHECK(seq.triangles == obj.triangles);
    CHECK(max_abs_diff(seq.positions, obj.positions) < 1e-4f);

    // The keys are 1/30 s apart: sampling at 30 fps gives the same frames.
    const MeshSequence at30 = read_gltf_morph((root / "gltf" / gltf).string(), 30);
    REQUIRE(at30.frame_count == obj.frame_count);
    CHECK(max_abs_diff(at30.positions, obj.positions) < 1e-4f);
}

}   // namespace

TEST_CASE("shared data: morph-sphere glTF matches its baked frames", "[io][data][gltf]") {
    const auto root = motex::test::require_shared_data("morph-sphere");
    check_gltf_against_frames(root, "AnimatedMorphSphere.gltf");
}

TEST_CASE("shared data: morph-cube glTF matches its baked frames", "[io][data][gltf]") {
    const auto root = motex::test::require_shared_data("morph-cube");
    check_gltf_against_frames(root, "AnimatedMorphCube.gltf");
}
