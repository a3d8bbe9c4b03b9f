// A glTF source's UVs and material carried through (issue 12): the textured sheet
// (fuzz/tiny_textured.h) written as a GLB source, built by the real `motex build`, exported by
// `motex synth -o x.glb` and by a real motexd's frames?format=glb; the Khronos glTF-Validator on
// both; textures from OBJ / PC2 sources stay without the sections.
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/format/mtex_layout.h"
#include "core/io/gltf_morph.h"
#include "core/io/load_animation.h"
#include "core/offline/mesh_sequence.h"
#include "core/runtime/motion_texture.h"
#include "fuzz/tiny_textured.h"
#include "tests/server_harness.h"
#include "tests/glb_chunks.h"
#include "tests/test_support.h"

using namespace motex;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = ::motex::test::source_dir();

std::string motex_cmd() { return "'" + test::binary("motex").string() + "'"; }

void run_ok(const std::string& cmd) {
    const auto r = test::run(cmd);
    INFO(cmd << "\n" << r.output);
    REQUIRE(r.status == 0);
}

std::vector<uint8_t> read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// What a GLB says about its surface: the base primitive's TEXCOORD_0 (as floats), its material
// with textures and samplers, and each image's bytes.
struct GlbSurface {
    std::vector<float> uv0;
    nlohmann::json material, textures, samplers;
    std::vector<std::vector<uint8_t>> images;
    std::vector<std::string> mime_types;
};

GlbSurface glb_surface(const std::vector<uint8_t>& b) {
    const test::Glb g = test::split_glb(b);
    const nlohmann::json& j = g.json;
    const uint8_t* bin = g.bin.data();
    const auto view = [&](size_t v) {
        const auto& bv = j["bufferViews"][v];
        const size_t off = bv.value("byteOffset", size_t(0)), len = bv["byteLength"];
        return std::vector<uint8_t>(bin + off, bin + off + len);
    };
    GlbSurface s;
    const auto& prim = j["meshes"][0]["primitives"][0];
    if (prim["attributes"].contains("TEXCOORD_0")) {
        const auto& a = j["accessors"][size_t(prim["attributes"]["TEXCOORD_0"])];
        CHECK(a["componentType"] == 5126);
        CHECK(a["type"] == "VEC2");
        const auto bytes = view(a["bufferView"]);
        s.uv0.resize(size_t(a["count"]) * 2);
        REQUIRE(bytes.size() >= s.uv0.size() * 4);
        std::memcpy(s.uv0.data(), bytes.data(), s.uv0.size() * 4);
    }
    if (prim.contains("material")) s.material = j["materials"][size_t(prim["material"])];
    s.textures = j.value("textures", nlohmann::json::array());
    s.samplers = j.value("samplers", nlohmann::json::array());
    for (const auto& img : j.value("images", nlohmann::json::array())) {
        s.images.push_back(view(img["bufferView"]));
        s.mime_types.push_back(img["mimeType"]);
    }
    for (const auto& t : prim["targets"]) CHECK(!t.contains("TEXCOORD_0"));   // UVs are written once
    return s;
}

// The source's surface, as every export must carry it.
void check_surface(const GlbSurface& g, const MeshSequence& src) {
    CHECK(g.uv0 == src.uv0);
    CHECK(g.material == src.material.doc["material"]);
    CHECK(g.textures == src.material.doc["textures"]);
    CHECK(g.samplers == src.material.doc["samplers"]);
    REQUIRE(g.images.size() == src.material.images.size());
    for (size_t i = 0; i < g.images.size(); ++i) {
        CHECK(g.images[i] == src.material.images[i]);
        CHECK(g.mime_types[i] == "image/png");
    }
}

// The textured sheet as a GLB source in `dir`, built into tiny-textured.mtex by `motex build`.
struct TexturedFixture {
    test::TempDir dir{"gltf-surface"};
    MeshSequence src = fuzz::tiny_textured_sequence(24);
    fs::path source = dir / "tiny-textured.glb";
    fs::path lib = dir / "lib";
    fs::path mtex = lib / "tiny-textured.mtex";
    TexturedFixture() {
        fs::create_directories(lib);
        save_animation(src, source.string());
        run_ok(motex_cmd() + " build '" + source.string() + "' -o '" + mtex.string() + "'");
    }
};

}   // namespace

TEST_CASE("a textured glTF source builds into a texture holding its UVs and material, and motex info says so",
          "[gltf_surface]") {
    TexturedFixture fx;
    // The loader reads the source's surface back exactly (what the builder stores).
    const MeshSequence loaded = load_animation(fx.source.string(), {});
    CHECK(loaded.uv0 == fx.src.uv0);
    CHECK(loaded.material.doc == fx.src.material.doc);
    CHECK(loaded.material.images == fx.src.material.images);

    auto tex = MotionTexture::open(fx.mtex.string());
    REQUIRE(tex->uv0().size() == size_t(tex->vertex_count()) * 2);
    CHECK(std::vector<float>(tex->uv0().begin(), tex->uv0().end()) == fx.src.uv0);
    CHECK(tex->material() == fx.src.material.doc);
    REQUIRE(tex->material_images().size() == 2);
    for (size_t i = 0; i < 2; ++i) {
        const auto img = tex->material_images()[i];
        CHECK(std::vector<uint8_t>(img.begin(), img.end()) == fx.src.material.images[i]);
    }
    const auto r = test::run(motex_cmd() + " info '" + fx.mtex.string() + "'");
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(r.output.find("surface: UVs (TEXCOORD_0), material \"sheet\" (2 textures, 2 images") != std::string::npos);
    const auto j = test::run(motex_cmd() + " info --json '" + fx.mtex.string() + "'");
    const auto d = nlohmann::json::parse(j.output);
    CHECK(d["surface"]["uv0"] == true);
    CHECK(d["surface"]["material"]["textures"] == 2);
}

TEST_CASE("synth -o x.glb and frames?format=glb carry the source's UVs, material and images, once", "[gltf_surface]") {
    TexturedFixture fx;
    run_ok(motex_cmd() + " synth '" + fx.mtex.string() + "' -n 2000 --seed 5 -o '" + (fx.dir / "synth.glb").string() +
           "'");
    const auto synth = read_bytes(fx.dir / "synth.glb");
    check_surface(glb_surface(synth), fx.src);

    test::Motexd d(fx.lib);
    auto c = d.client();
    auto r = c.Get("/v1/textures/tiny-textured/frames?n=2000&seed=5&format=glb");
    REQUIRE(r);
    REQUIRE(r->status == 200);
    const std::vector<uint8_t> served(r->body.begin(), r->body.end());
    check_surface(glb_surface(served), fx.src);

    // The textured GLB is a glTF source again: read back, it has the same surface.
    const MeshSequence back = read_gltf_morph_bytes(served, "served.glb", "");
    CHECK(back.uv0 == fx.src.uv0);
    CHECK(back.material.doc == fx.src.material.doc);
    CHECK(back.material.images == fx.src.material.images);

    // Written once, not per frame or per target: one TEXCOORD_0, one copy of each image.
    const auto j = nlohmann::json::parse(served.begin() + 20, served.begin() + 20 + served[12] + (served[13] << 8));
    CHECK(j["images"].size() == 2);
    CHECK(j["materials"].size() == 1);
}

TEST_CASE("textured GLBs from synth and frames?format=glb pass the Khronos glTF-Validator with 0 errors",
          "[gltf_surface][node]") {
    const fs::path validator = kSource / "tests" / "node" / "node_modules" / "gltf-validator";
    if (!fs::exists(validator)) test::skip_missing(validator);
    TexturedFixture fx;
    run_ok(motex_cmd() + " synth '" + fx.mtex.string() + "' -n 2000 --seed 5 -o '" + (fx.dir / "synth.glb").string() +
           "'");
    run_ok(motex_cmd() + " synth '" + fx.mtex.string() + "' -n 300 --seed 2 --no-normals -o '" +
           (fx.dir / "flat.glb").string() + "'");
    {
        test::Motexd d(fx.lib);
        auto c = d.client();
        auto r = c.Get("/v1/textures/tiny-textured/frames?n=500&seed=9&format=glb");
        REQUIRE(r);
        REQUIRE(r->status == 200);
        std::ofstream(fx.dir / "served.glb", std::ios::binary) << r->body;
    }
    std::vector<fs::path> files = {fx.source, fx.dir / "synth.glb", fx.dir / "flat.glb", fx.dir / "served.glb"};
    // The shared morph-sphere has a material (factors only): carried and valid too.
    if (const auto sphere = test::shared_data("morph-sphere/gltf/AnimatedMorphSphere.gltf")) {
        const fs::path m = fx.dir / "sphere.mtex";
        run_ok(motex_cmd() + " build '" + sphere->string() + "' -o '" + m.string() + "'");
        run_ok(motex_cmd() + " synth '" + m.string() + "' -n 300 --seed 1 -o '" + (fx.dir / "sphere.glb").string() +
               "'");
        const GlbSurface s = glb_surface(read_bytes(fx.dir / "sphere.glb"));
        CHECK(s.uv0.empty());   // the sphere has no TEXCOORD_0
        CHECK(s.material["name"] == "No Name");
        CHECK(s.material["pbrMetallicRoughness"]["roughnessFactor"] == 0.5);
        CHECK(s.material["pbrMetallicRoughness"]["metallicFactor"] == 0.0);
        files.push_back(fx.dir / "sphere.glb");
    }
    for (const fs::path& f : files) {
        const auto r =
            test::run("node '" + (kSource / "tests" / "gltf_validate.mjs").string() + "' '" + f.string() + "'");
        INFO(r.output);
        CHECK(r.status == 0);
        CHECK(r.output.find(" 0 errors") != std::string::npos);
    }
}

TEST_CASE("textures from OBJ / PC2 sources have no surface sections, and their GLBs no UVs or material",
          "[gltf_surface]") {
    auto tex = test::demo_texture("flag");
    CHECK(tex->uv0().empty());
    CHECK(tex->material().is_null());
    CHECK(tex->material_images().empty());
    const auto table = tex->bytes().subspan(mtex_layout::kHeaderSize);
    uint32_t count;
    std::memcpy(&count, tex->bytes().data() + 12, 4);
    for (uint32_t i = 0; i < count; ++i) {
        uint32_t id;
        std::memcpy(&id, table.data() + i * mtex_layout::kTableEntrySize, 4);
        CHECK(id != mtex_layout::kUv0);
        CHECK(id != mtex_layout::kMatl);
        CHECK(id != mtex_layout::kMimg);
    }
    test::TempDir tmp("gltf-surface-plain");
    const fs::path m = tmp / "flag.mtex";
    std::ofstream(m, std::ios::binary)
        .write(reinterpret_cast<const char*>(tex->bytes().data()), std::streamsize(tex->bytes().size()));
    run_ok(motex_cmd() + " synth '" + m.string() + "' -n 20 -o '" + (tmp / "flag.glb").string() + "'");
    const GlbSurface s = glb_surface(read_bytes(tmp / "flag.glb"));
    CHECK(s.uv0.empty());
    CHECK(s.material.is_null());
    CHECK(s.images.empty());
    const auto r = test::run(motex_cmd() + " info '" + m.string() + "'");
    CHECK(r.output.find("surface: no UVs, no material") != std::string::npos);
}

// BENCHMARKS.md "GLB export": the size a surface adds to a 2,000-frame GLB (pdance with planar
// UVs and a 256 x 256 PNG, stored uncompressed: 197 KB). Not a check, a measurement:
//   build/tests/test_gltf_surface "[.glb_size]"
TEST_CASE("GLB size of 2,000 pdance frames with and without a surface", "[.glb_size]") {
    const fs::path pdance = test::require_shared_data("pdance");
    MeshSequence seq = load_animation(pdance.string(), {});
    const Bounds b = bounds(seq);
    for (uint32_t v = 0; v < seq.vertex_count; ++v)
        seq.uv0.insert(seq.uv0.end(),
                       {(seq.frame(0)[3 * v] - b.min[0]) / (b.max[0] - b.min[0]),
                        (seq.frame(0)[3 * v + 1] - b.min[1]) / (b.max[1] - b.min[1])});
    MeshSequence plain = fuzz::tiny_textured_sequence(2);   // borrow its material, with a bigger image
    seq.material = plain.material;
    seq.material.images = {fuzz::checker_png(256, 200, 40, 40), plain.material.images[1]};
    for (size_t i = 0; i < 2; ++i) seq.material.doc["images"][i]["byteLength"] = seq.material.images[i].size();
    test::TempDir tmp("glb-size");
    const fs::path textured = tmp / "pdance-textured.mtex";
    const auto built = test::build_in_memory(seq);
    std::ofstream(textured, std::ios::binary)
        .write(reinterpret_cast<const char*>(built->bytes().data()), std::streamsize(built->bytes().size()));
    const fs::path untextured = tmp / "pdance.mtex";
    const auto bytes = test::shared_mtex_bytes(pdance);
    std::ofstream(untextured, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    for (const fs::path& m : {untextured, textured}) {
        run_ok(motex_cmd() + " synth '" + m.string() + "' -n 2000 --seed 1 -o '" + (tmp / "out.glb").string() + "'");
        size_t images = 0;
        for (const auto& i : glb_surface(read_bytes(tmp / "out.glb")).images) images += i.size();
        std::printf("%s: %zu bytes (images %zu)\n", m.filename().c_str(), size_t(fs::file_size(tmp / "out.glb")),
                    images);
    }
}
