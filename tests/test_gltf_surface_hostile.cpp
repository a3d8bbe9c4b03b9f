// Hostile surfaces (issue 12): glTF sources whose UVs, material or images are malformed, too
// large or point outside their folder, and .mtex files with bad UV0 / MATL / MIMG sections.
// Every one is an InputError naming the file and what is wrong, never a crash.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "core/format/content_hash.h"
#include "core/format/error.h"
#include "core/format/mtex_layout.h"
#include "core/io/gltf_morph.h"
#include "core/offline/build.h"
#include "core/offline/mtex_file.h"
#include "core/runtime/motion_texture.h"
#include "fuzz/tiny_textured.h"
#include "tests/hostile_gltf.h"
#include "tests/server_harness.h"
#include "tests/test_support.h"

using namespace motex;
using motex::test::CraftedGltf;
namespace fs = std::filesystem;

namespace {

template <class F>
std::string input_error(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    FAIL("no InputError");
    return "";
}

void write_file(const fs::path& p, const std::vector<uint8_t>& b) {
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

// Appends `bytes` to the crafted file's BIN as a new buffer view; returns its index.
size_t add_view(CraftedGltf& g, const std::vector<uint8_t>& bytes) {
    while (g.bin.size() % 4) g.bin.push_back(0);
    const size_t at = g.bin.size();
    g.bin.insert(g.bin.end(), bytes.begin(), bytes.end());
    while (g.bin.size() % 4) g.bin.push_back(0);
    g.json["buffers"][0]["byteLength"] = g.bin.size();
    g.json["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at}, {"byteLength", bytes.size()}});
    return g.json["bufferViews"].size() - 1;
}

// TEXCOORD_0 of `count` elements of `component` type from `bytes`.
void add_uv(CraftedGltf& g, const std::vector<uint8_t>& bytes, int component, size_t count, bool normalized) {
    nlohmann::json a = {
        {"bufferView", add_view(g, bytes)}, {"componentType", component}, {"count", count}, {"type", "VEC2"}};
    if (normalized) a["normalized"] = true;
    g.json["accessors"].push_back(a);
    g.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = g.json["accessors"].size() - 1;
}
void add_float_uv(CraftedGltf& g, std::vector<float> uv) {
    std::vector<uint8_t> b(uv.size() * 4);
    std::memcpy(b.data(), uv.data(), b.size());
    add_uv(g, b, 5126, uv.size() / 2, false);
}

// A material whose base color texture is `image` (a glTF image object).
void add_material(CraftedGltf& g, const nlohmann::json& image, int tex_coord = 0) {
    nlohmann::json ref = {{"index", 0}};
    if (tex_coord) ref["texCoord"] = tex_coord;
    g.json["materials"] = {{{"name", "m"},
                            {"pbrMetallicRoughness", {{"baseColorTexture", ref}, {"roughnessFactor", 0.25}}},
                            {"doubleSided", true}}};
    g.json["textures"] = {{{"source", 0}}};
    g.json["images"] = nlohmann::json::array({image});   // not {image}: clang copies one element
    g.json["meshes"][0]["primitives"][0]["material"] = 0;
}

const std::vector<uint8_t> kPng = fuzz::checker_png(4, 10, 20, 30);

std::string base64(const std::vector<uint8_t>& b) {
    static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string s;
    for (size_t i = 0; i < b.size(); i += 3) {
        const size_t n = std::min<size_t>(3, b.size() - i);
        uint32_t v = uint32_t(b[i]) << 16;
        if (n > 1) v |= uint32_t(b[i + 1]) << 8;
        if (n > 2) v |= b[i + 2];
        for (size_t k = 0; k < 4; ++k) s += k <= n ? t[(v >> (18 - 6 * k)) & 63] : '=';
    }
    return s;
}

MeshSequence load_glb(const CraftedGltf& g, const std::string& folder = "", const LoadLimits& limits = {}) {
    return read_gltf_morph_bytes(g.glb(), "crafted.glb", folder, 30.0f, limits);
}

}   // namespace

TEST_CASE("glTF surface: float, normalized u8 and u16 UVs load per vertex, and an image from a data: uri",
          "[gltf_surface][io]") {
    CraftedGltf f;
    add_float_uv(f, {0, 0, 1, 0, 0.5f, 1});
    CHECK(load_glb(f).uv0 == std::vector<float>{0, 0, 1, 0, 0.5f, 1});

    CraftedGltf u8;
    add_uv(u8, {0, 255, 51, 0, 255, 255}, 5121, 3, true);
    CHECK(load_glb(u8).uv0 == std::vector<float>{0, 1, 0.2f, 0, 1, 1});
    CraftedGltf u16;
    std::vector<uint16_t> q = {0, 65535, 13107, 0, 65535, 65535};
    std::vector<uint8_t> qb(q.size() * 2);
    std::memcpy(qb.data(), q.data(), qb.size());
    add_uv(u16, qb, 5123, 3, true);
    CHECK(load_glb(u16).uv0 == std::vector<float>{0, 1, 0.2f, 0, 1, 1});

    add_material(f, {{"uri", "data:image/png;base64," + base64(kPng)}});
    const MeshSequence s = load_glb(f);
    REQUIRE(s.material.images.size() == 1);
    CHECK(s.material.images[0] == kPng);
    CHECK(s.material.doc["material"]["pbrMetallicRoughness"]["baseColorTexture"]["index"] == 0);
    CHECK(s.material.doc["material"]["doubleSided"] == true);
    CHECK(s.material.doc["images"][0]["mimeType"] == "image/png");
}

TEST_CASE("glTF surface: an image file next to the glTF loads, and a uri outside its folder fails cleanly",
          "[gltf_surface][io]") {
    test::TempDir tmp("surface-uri");
    fs::create_directories(tmp / "upload");
    write_file(tmp / "upload" / "skin tex.png", kPng);
    write_file(tmp / "outside.png", kPng);
    CraftedGltf g;
    add_float_uv(g, {0, 0, 1, 0, 0.5f, 1});
    add_material(g, {{"uri", "skin%20tex.png"}});
    write_file(tmp / "upload" / "ok.glb", g.glb());
    const MeshSequence s = read_gltf_morph((tmp / "upload" / "ok.glb").string());
    REQUIRE(s.material.images.size() == 1);
    CHECK(s.material.images[0] == kPng);

    for (const std::string& uri :
         std::vector<std::string>{"../outside.png", (tmp / "outside.png").string(), "%2E%2E/outside.png"}) {
        INFO(uri);
        add_material(g, {{"uri", uri}});
        write_file(tmp / "upload" / "bad.glb", g.glb());
        const std::string e = input_error([&] { read_gltf_morph((tmp / "upload" / "bad.glb").string()); });
        CHECK(e.find("bad.glb:images[0]") != std::string::npos);
        CHECK(e.find("outside the glTF's folder") != std::string::npos);
        CHECK(e.find("outside.png") == std::string::npos);   // nothing about the file named
    }
    // Bytes without a folder (what a fuzzer or an in-memory caller passes): no file at all.
    add_material(g, {{"uri", "skin%20tex.png"}});
    CHECK(input_error([&] { load_glb(g); }).find("may read none") != std::string::npos);
    add_material(g, {{"uri", "missing.png"}});
    CHECK(input_error([&] { load_glb(g, (tmp / "upload").string()); }).find("does not exist") != std::string::npos);
}

TEST_CASE("glTF surface: hostile UVs and images are InputErrors naming the file and where", "[gltf_surface][io]") {
    {   // UV count != vertex count
        CraftedGltf g;
        add_float_uv(g, {0, 0, 1, 0});
        const std::string e = input_error([&] { load_glb(g); });
        CHECK(e.find("crafted.glb:meshes[0].primitives[0].attributes.TEXCOORD_0") != std::string::npos);
        CHECK(e.find("has 2 elements, POSITION has 3") != std::string::npos);
    }
    {   // non-finite UV
        CraftedGltf g;
        add_float_uv(g, {0, 0, std::numeric_limits<float>::quiet_NaN(), 0, 1, 1});
        CHECK(input_error([&] { load_glb(g); }).find("vertex 1") != std::string::npos);
    }
    {   // UV accessor reading past its buffer view
        CraftedGltf g;
        add_float_uv(g, {0, 0, 1, 0, 0.5f, 1});
        g.json["accessors"].back()["byteOffset"] = 16;
        CHECK(input_error([&] { load_glb(g); }).find("reads past the end of buffer view") != std::string::npos);
    }
    {   // an image's buffer view past the end of its buffer
        CraftedGltf g;
        add_float_uv(g, {0, 0, 1, 0, 0.5f, 1});
        const size_t v = add_view(g, kPng);
        g.json["bufferViews"][v]["byteLength"] = 1 << 20;
        add_material(g, {{"bufferView", v}, {"mimeType", "image/png"}});
        const std::string e = input_error([&] { load_glb(g); });
        CHECK(e.find("crafted.glb:") != std::string::npos);
        CHECK(e.find("past the end") != std::string::npos);
    }
    {   // an image over the limit, in a buffer view and as a data: uri
        CraftedGltf g;
        add_float_uv(g, {0, 0, 1, 0, 0.5f, 1});
        add_material(g, {{"bufferView", add_view(g, kPng)}, {"mimeType", "image/png"}});
        LoadLimits small;
        small.max_image_bytes = 40;
        CHECK(input_error([&] { load_glb(g, "", small); }).find("over the limit of 40 bytes") != std::string::npos);
        add_material(g, {{"uri", "data:image/png;base64," + base64(kPng)}});
        CHECK(input_error([&] { load_glb(g, "", small); }).find("over the limit of 40 bytes") != std::string::npos);
        CHECK(load_glb(g).material.images.size() == 1);   // the default limit takes it
    }
    {   // not PNG / JPEG
        CraftedGltf g;
        add_float_uv(g, {0, 0, 1, 0, 0.5f, 1});
        add_material(g, {{"bufferView", add_view(g, {'G', 'I', 'F', '8', '9', 'a', 0, 0})}, {"mimeType", "image/png"}});
        CHECK(input_error([&] { load_glb(g); }).find("images[0]: is neither PNG nor JPEG") != std::string::npos);
    }
    {   // a material factor out of range, a texture that does not exist
        CraftedGltf g;
        add_float_uv(g, {0, 0, 1, 0, 0.5f, 1});
        add_material(g, {{"bufferView", add_view(g, kPng)}, {"mimeType", "image/png"}});
        g.json["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = 7;
        CHECK(input_error([&] { load_glb(g); }).find("roughnessFactor must be in") != std::string::npos);
        g.json["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = 1;
        g.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = 3;
        CHECK(input_error([&] { load_glb(g); }).find("textures[3], which does not exist") != std::string::npos);
    }
}

TEST_CASE("glTF surface: textures on another TEXCOORD, or without UVs, are left out, and the factors stay",
          "[gltf_surface][io]") {
    CraftedGltf g;
    add_material(g, {{"bufferView", add_view(g, kPng)}, {"mimeType", "image/png"}});   // no TEXCOORD_0
    MeshSequence s = load_glb(g);
    CHECK(s.uv0.empty());
    CHECK(!s.material.doc["material"]["pbrMetallicRoughness"].contains("baseColorTexture"));
    CHECK(s.material.doc["material"]["pbrMetallicRoughness"]["roughnessFactor"] == 0.25);
    CHECK(s.material.images.empty());
    add_float_uv(g, {0, 0, 1, 0, 0.5f, 1});
    add_material(g, {{"bufferView", add_view(g, kPng)}, {"mimeType", "image/png"}}, 1);   // texCoord 1
    s = load_glb(g);
    CHECK(!s.material.doc["material"]["pbrMetallicRoughness"].contains("baseColorTexture"));
    CHECK(s.material.images.empty());
}

namespace {

// A textured .mtex, and edits of it that keep its content hash right (so open() reaches the
// section checks, as a hand-made or fuzzed file would).
struct MtexEdit {
    std::vector<uint8_t> bytes;
    MtexEdit() {
        BuildParams p;
        p.grid_error = 0;
        bytes = serialize_mtex(build_texture(fuzz::tiny_textured_sequence(12), p));
    }
    size_t entry(uint32_t id) const {
        uint32_t count;
        std::memcpy(&count, bytes.data() + 12, 4);
        for (size_t i = 0; i < count; ++i) {
            const size_t e = mtex_layout::kHeaderSize + i * mtex_layout::kTableEntrySize;
            uint32_t v;
            std::memcpy(&v, bytes.data() + e, 4);
            if (v == id) return e;
        }
        FAIL("no such section");
        return 0;
    }
    uint64_t u64(size_t at) const {
        uint64_t v;
        std::memcpy(&v, bytes.data() + at, 8);
        return v;
    }
    uint8_t* data(uint32_t id) { return bytes.data() + u64(entry(id) + 8); }
    uint64_t size(uint32_t id) const { return u64(entry(id) + 16); }
    void set_size(uint32_t id, uint64_t n) { std::memcpy(bytes.data() + entry(id) + 16, &n, 8); }
    void set_id(uint32_t id, const char (&to)[5]) {
        const uint32_t v = mtex_layout::fourcc(to);
        std::memcpy(bytes.data() + entry(id), &v, 4);
    }
    // MATL's text replaced (padded with spaces to its size; shorter only).
    void set_matl(const std::string& text) {
        REQUIRE(text.size() <= size(mtex_layout::kMatl));
        std::memset(data(mtex_layout::kMatl), ' ', size(mtex_layout::kMatl));
        std::memcpy(data(mtex_layout::kMatl), text.data(), text.size());
    }
    std::string open_error() {
        const ContentHash h = content_hash(std::span<const uint8_t>(bytes).subspan(mtex_layout::kHeaderSize));
        std::memcpy(bytes.data() + mtex_layout::kHashOffset, h.bytes.data(), h.bytes.size());
        return input_error([&] { MotionTexture::from_bytes(bytes, "crafted.mtex"); });
    }
};

}   // namespace

TEST_CASE(".mtex surface sections: bad UV0, MATL and MIMG fail open with the file and offset", "[gltf_surface]") {
    using namespace mtex_layout;
    {
        MtexEdit m;   // the unedited file opens
        auto tex = MotionTexture::from_bytes(m.bytes, "ok.mtex");
        CHECK(tex->uv0().size() == 24);
        CHECK(tex->material_images().size() == 2);
    }
    const auto has = [](const std::string& e, const std::string& part) {
        INFO(e);
        CHECK(e.find("crafted.mtex:offset ") == 0);
        CHECK(e.find(part) != std::string::npos);
    };
    {
        MtexEdit m;
        m.set_size(kUv0, m.size(kUv0) - 8);
        has(m.open_error(), "section UV0 is 88 bytes, expected 96 (vertex_count * 2 floats)");
    }
    {
        MtexEdit m;
        const float inf = std::numeric_limits<float>::infinity();
        std::memcpy(m.data(kUv0) + 4 * 7, &inf, 4);
        has(m.open_error(), "UV0: texture coordinate inf of vertex 3 is not a finite number");
    }
    {
        MtexEdit m;
        m.set_matl("{\"material\": ");
        has(m.open_error(), "MATL is not valid JSON");
    }
    {
        MtexEdit m;
        m.set_matl("[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]");
        has(m.open_error(), "MATL nests deeper than 6 levels");
    }
    {
        MtexEdit m;
        nlohmann::json doc = MotionTexture::from_bytes(m.bytes, "x")->material();
        doc["material"].erase("emissiveFactor");   // room for what replaces it
        doc["material"]["extras"] = 1;
        m.set_matl(doc.dump());
        has(m.open_error(), "MATL: material.extras is not allowed");
    }
    {
        MtexEdit m;
        nlohmann::json doc = MotionTexture::from_bytes(m.bytes, "x")->material();
        doc["images"][1]["byteLength"] = size_t(doc["images"][1]["byteLength"]) - 1;
        m.set_matl(doc.dump());
        has(m.open_error(), "section MIMG has 1 bytes no image uses");
        doc["material"].erase("emissiveFactor");   // room for the longer number
        doc["images"][1]["byteLength"] = 1 << 30;
        m.set_matl(doc.dump());
        has(m.open_error(), "MATL's images need more bytes than section MIMG's");
    }
    {
        MtexEdit m;
        m.data(kMimg)[0] = 'G';   // the first image's PNG signature
        has(m.open_error(), "MATL: images[0] is neither PNG nor JPEG");
    }
    {
        MtexEdit m;
        m.set_id(kMatl, "XXXX");   // MIMG left without its MATL
        has(m.open_error(), "section MIMG without MATL");
    }
}

TEST_CASE(
    "server: an uploaded .glb whose image uri leaves the upload fails cleanly, and a textured one serves its surface",
    "[gltf_surface]") {
    test::ServerLibrary lib("surface-upload", "surface-token");
    test::Motexd d(lib.lib, lib.auth());
    auto c = d.client();
    const httplib::Headers bearer = {{"Authorization", "Bearer surface-token"}};
    const auto upload = [&](const std::string& id, const std::vector<uint8_t>& glb) {
        auto up =
            c.Put(("/v1/textures/" + id).c_str(), bearer, std::string(glb.begin(), glb.end()), "model/gltf-binary");
        REQUIRE(up);
        INFO(up->body);
        REQUIRE(up->status == 202);
        const std::string job = nlohmann::json::parse(up->body)["id"];
        nlohmann::json j;
        for (int i = 0; i < 1200; ++i) {
            j = test::json_of(c.Get(("/v1/jobs/" + job).c_str()));
            if (j["state"] == "done" || j["state"] == "failed") break;
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        return j;
    };
    for (const std::string& uri : std::vector<std::string>{"../../../../etc/passwd", "/etc/passwd"}) {
        CraftedGltf g;
        add_float_uv(g, {0, 0, 1, 0, 0.5f, 1});
        add_material(g, {{"uri", uri}});
        const nlohmann::json job = upload("stolen", g.glb());
        INFO(job.dump());
        CHECK(job["state"] == "failed");
        const std::string error = job["error"].dump();
        CHECK(error.find("images[0]") != std::string::npos);
        CHECK(error.find("outside the glTF's folder") != std::string::npos);
        CHECK(error.find("passwd") == std::string::npos);
    }
    test::check_error(c.Get("/v1/textures/stolen"), 404);

    const MeshSequence src = fuzz::tiny_textured_sequence(24);
    const nlohmann::json ok = upload("sheet", glb_bytes(src));
    INFO(ok.dump());
    REQUIRE(ok["state"] == "done");
    auto r = c.Get("/v1/textures/sheet/frames?n=50&seed=3&format=glb");
    REQUIRE(r);
    REQUIRE(r->status == 200);
    const MeshSequence back =
        read_gltf_morph_bytes(std::vector<uint8_t>(r->body.begin(), r->body.end()), "served.glb", "");
    CHECK(back.uv0 == src.uv0);
    CHECK(back.material.doc == src.material.doc);
    CHECK(back.material.images == src.material.images);
}
