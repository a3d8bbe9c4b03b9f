// A glTF source's node transform (issue 16): kept in the .mtex (section XFRM) while every
// position stays world space, and undone by the exports the Blender workflow uses (`motex synth
// -o x.pc2` and `motex export-base`, local space by default; --space world keeps the texture's).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "core/format/content_hash.h"
#include "core/format/error.h"
#include "core/format/mtex_layout.h"
#include "core/format/node_transform.h"
#include "core/io/base_mesh.h"
#include "core/io/gltf_morph.h"
#include "core/io/obj_sequence.h"
#include "core/io/pc2.h"
#include "core/offline/build.h"
#include "core/offline/mtex_file.h"
#include "core/runtime/motion_texture.h"
#include "fuzz/tiny_textured.h"
#include "tests/glb_chunks.h"
#include "tests/hostile_gltf.h"
#include "tests/test_support.h"

using namespace motex;
namespace fs = std::filesystem;

namespace {

// Translation, a rotation of 60 degrees about (1, 1, 0) / sqrt 2, scale (3, 2, 0.5): T R S.
NodeMatrix trs() {
    const double c = std::cos(std::numbers::pi / 3), s = std::sin(std::numbers::pi / 3), k = 1 / std::sqrt(2.0);
    const double x = k, y = k, z = 0;   // Rodrigues: R = c I + s [a]x + (1 - c) a a^T
    const double r[3][3] = {{c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s},
                            {y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s},
                            {z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)}};
    const double scale[3] = {3, 2, 0.5}, t[3] = {0.5, -2, 1.25};
    NodeMatrix m = kIdentityMatrix;
    for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) m[size_t(4 * col + row)] = r[row][col] * scale[col];
        m[size_t(12 + row)] = t[row];
    }
    return m;
}

std::vector<uint8_t> read_bytes(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), {}};
}

void write_bytes(const fs::path& p, const std::vector<uint8_t>& b) {
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

// The tiny textured sheet as a glTF source whose node carries `m`: its frames load as m x them.
fs::path transformed_source(const test::TempDir& dir, const NodeMatrix& m) {
    GlbOptions options;
    options.node_matrix = m;
    const fs::path p = dir / "moved.glb";
    write_glb(fuzz::tiny_textured_sequence(24), p.string(), options);
    return p;
}

std::string motex_exe() { return test::binary("motex").string(); }

test::RunResult run_ok(const std::string& cmd) {
    const auto r = test::run(cmd);
    INFO(cmd << "\n" << r.output);
    REQUIRE(r.status == 0);
    return r;
}

// Every point of `local` taken by `m` is `world`'s, within float rounding of both.
void check_local_is_inverse_of_world(const MeshSequence& local, const MeshSequence& world, const NodeMatrix& m) {
    REQUIRE(local.positions.size() == world.positions.size());
    std::vector<float> back = local.positions;
    transform_points(m, back);
    const float diagonal = bounds(world).diagonal();
    float worst = 0;
    for (size_t i = 0; i < back.size(); ++i) worst = std::max(worst, std::fabs(back[i] - world.positions[i]));
    INFO("largest difference " << worst << " of a diagonal of " << diagonal);
    CHECK(worst <= 1e-5f * diagonal);
    CHECK(local.positions != world.positions);   // the transform was not the identity
}

// A .mtex with its XFRM replaced by `m` (and the content hash fixed, as a crafted file has).
std::vector<uint8_t> with_xfrm(std::vector<uint8_t> bytes, std::span<const double> m, uint64_t size = 128) {
    uint32_t count;
    std::memcpy(&count, bytes.data() + 12, 4);
    for (size_t i = 0; i < count; ++i) {
        const size_t e = mtex_layout::kHeaderSize + i * mtex_layout::kTableEntrySize;
        uint32_t id;
        std::memcpy(&id, bytes.data() + e, 4);
        if (id != mtex_layout::kXfrm) continue;
        uint64_t at;
        std::memcpy(&at, bytes.data() + e + 8, 8);
        std::memcpy(bytes.data() + at, m.data(), m.size_bytes());
        std::memcpy(bytes.data() + e + 16, &size, 8);
    }
    const ContentHash h = content_hash(std::span<const uint8_t>(bytes).subspan(mtex_layout::kHeaderSize));
    std::memcpy(bytes.data() + mtex_layout::kHashOffset, h.bytes.data(), h.bytes.size());
    return bytes;
}

std::string open_error(const std::vector<uint8_t>& bytes) {
    try {
        MotionTexture::from_bytes(bytes, "crafted.mtex");
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

}   // namespace

TEST_CASE("node matrix: inverse_affine undoes a TRS, and singular, non-affine or huge matrices are refused",
          "[node_transform]") {
    const NodeMatrix m = trs();
    CHECK(node_matrix_problem(m).empty());
    CHECK(node_matrix_problem(kIdentityMatrix).empty());
    const NodeMatrix inv = inverse_affine(m);
    std::vector<float> p = {1, 2, 3, -4, 0.5f, 7};
    const std::vector<float> original = p;
    transform_points(m, p);
    CHECK(p != original);
    transform_points(inv, p);
    for (size_t i = 0; i < p.size(); ++i) CHECK(p[i] == Approx(original[i]).margin(1e-5));

    NodeMatrix bad = m;
    bad[0] = bad[1] = bad[2] = 0;   // a zero column (scale 0 on x)
    CHECK(node_matrix_problem(bad).find("singular") != std::string::npos);
    bad = m;
    bad[3] = 1;   // the last row
    CHECK(node_matrix_problem(bad).find("not affine") != std::string::npos);
    bad = m;
    bad[13] = std::numeric_limits<double>::quiet_NaN();
    CHECK(node_matrix_problem(bad).find("entry 13") != std::string::npos);
    bad = m;
    bad[12] = 1e16;
    CHECK(node_matrix_problem(bad).find("entry 12") != std::string::npos);
    bad = m;   // column 2 = column 0 + 1e-12: nearly coplanar
    for (int r = 0; r < 3; ++r) bad[size_t(8 + r)] = bad[size_t(r)] + 1e-12;
    CHECK(node_matrix_problem(bad).find("singular") != std::string::npos);
    CHECK(node_matrix_problem(std::vector<double>(15, 1.0)) == "has 15 numbers, not 16");
    // A uniform tiny scale is not singular: the test is relative.
    NodeMatrix tiny = kIdentityMatrix;
    tiny[0] = tiny[5] = tiny[10] = 1e-9;
    CHECK(node_matrix_problem(tiny).empty());
}

TEST_CASE("XFRM: a glTF node's matrix is kept in the .mtex, covered by the version, absent for the identity",
          "[node_transform]") {
    test::TempDir dir("xfrm");
    const NodeMatrix m = trs();
    const MeshSequence moved = read_gltf_morph(transformed_source(dir, m).string());
    REQUIRE(moved.node_transform);
    CHECK(*moved.node_transform == m);
    // The positions are world space, as before: the node's matrix applied to the sheet.
    MeshSequence world = fuzz::tiny_textured_sequence(24);
    transform_points(m, world.positions);
    for (size_t i = 0; i < world.positions.size(); ++i)
        REQUIRE(moved.positions[i] == Approx(world.positions[i]).margin(1e-6));

    BuildParams p;
    p.grid_error = 0;
    const auto bytes = serialize_mtex(build_texture(moved, p));
    const auto tex = MotionTexture::from_bytes(bytes, "moved.mtex");
    REQUIRE(tex->node_transform().size() == 16);
    CHECK(std::equal(m.begin(), m.end(), tex->node_transform().begin()));

    // Another matrix, the same frames: another version (the hash covers XFRM).
    NodeMatrix other = m;
    other[12] += 1;
    MeshSequence same = moved;
    same.node_transform = other;
    const auto other_tex = MotionTexture::from_bytes(serialize_mtex(build_texture(same, p)), "other.mtex");
    CHECK(other_tex->version() != tex->version());

    // The identity (a node without a transform) writes no XFRM: local = world.
    const fs::path plain = dir / "plain.glb";
    write_glb(fuzz::tiny_textured_sequence(24), plain.string());
    const MeshSequence unmoved = read_gltf_morph(plain.string());
    CHECK_FALSE(unmoved.node_transform);
    CHECK(MotionTexture::from_bytes(serialize_mtex(build_texture(unmoved, p)), "plain.mtex")->node_transform().empty());
    CHECK(test::demo_texture("flag")->node_transform().empty());

    // A sequence's matrix is validated as any input.
    same.node_transform->at(0) = std::numeric_limits<double>::infinity();
    CHECK_THROWS_AS(validate(same, "same.gltf"), InputError);
}

TEST_CASE("hostile XFRM: a wrong size, a singular, non-affine or non-finite matrix fails open with file and offset",
          "[node_transform]") {
    test::TempDir dir("xfrm-hostile");
    BuildParams p;
    p.grid_error = 0;
    const auto good = serialize_mtex(build_texture(read_gltf_morph(transformed_source(dir, trs()).string()), p));
    REQUIRE(open_error(with_xfrm(good, trs())).empty());
    const auto has = [](const std::string& e, const std::string& part) {
        INFO(e);
        CHECK(e.find("crafted.mtex:offset ") == 0);
        CHECK(e.find(part) != std::string::npos);
    };
    has(open_error(with_xfrm(good, trs(), 120)), "section XFRM is 120 bytes, expected 128 (16 doubles)");
    NodeMatrix bad = trs();
    bad[4] = bad[5] = bad[6] = 0;
    has(open_error(with_xfrm(good, bad)), "XFRM: matrix is singular or nearly so");
    bad = trs();
    bad[7] = 2;
    has(open_error(with_xfrm(good, bad)), "XFRM: matrix is not affine");
    bad = trs();
    bad[14] = std::numeric_limits<double>::infinity();
    has(open_error(with_xfrm(good, bad)), "XFRM: matrix entry 14 is not a finite number");
}

TEST_CASE("hostile glTF: a mesh node whose world matrix is singular is an InputError naming the node",
          "[node_transform]") {
    // A parent that flattens x, and one whose columns 0 and 1 are nearly the same (a 1e-12 skew).
    const std::vector<nlohmann::json> parents = {
        {{"children", {0}}, {"scale", {0.0, 1.0, 1.0}}},
        {{"children", {0}}, {"matrix", {1, 0, 0, 0, 1, 1e-12, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}}}};
    for (const nlohmann::json& parent : parents) {
        test::CraftedGltf g;
        g.json["nodes"] = {{{"mesh", 0}}, parent};
        try {
            read_gltf_morph_bytes(g.glb(), "flat.glb", "");
            FAIL("no InputError");
        } catch (const InputError& e) {
            INFO(e.what());
            CHECK(std::string(e.what()).find("flat.glb") == 0);
            CHECK(std::string(e.what()).find("nodes[0]") != std::string::npos);
            CHECK(std::string(e.what()).find("singular") != std::string::npos);
        }
    }
    // A parent that moves a scaled child is fine: the child's world matrix is their product.
    test::CraftedGltf g;
    g.json["nodes"] = {{{"mesh", 0}, {"scale", {2, 2, 2}}}, {{"children", {0}}, {"translation", {0, 0, 5}}}};
    const MeshSequence seq = read_gltf_morph_bytes(g.glb(), "ok.glb", "");
    REQUIRE(seq.node_transform);
    CHECK((*seq.node_transform)[0] == 2);
    CHECK((*seq.node_transform)[14] == 5);
}

TEST_CASE(
    "local space: synth PC2 and export-base of a transformed glTF are inverse(node) x world, and --space world is "
    "the texture's",
    "[node_transform]") {
    test::TempDir dir("local-space");
    const NodeMatrix m = trs();
    const fs::path src = transformed_source(dir, m);
    const std::string mtex = (dir / "moved.mtex").string();
    run_ok(motex_exe() + " build '" + src.string() + "' -o '" + mtex + "' -q --grid-error 0");
    for (const char* out : {"local.pc2", "world.pc2", "default.pc2"})
        run_ok(motex_exe() + " synth '" + mtex + "' --seed 4 -n 200 -o '" + (dir / out).string() + "'" +
               (std::string(out) == "local.pc2"       ? " --space local"
                    : std::string(out) == "world.pc2" ? " --space world"
                                                      : ""));
    run_ok(motex_exe() + " export-base '" + mtex + "' -o '" + (dir / "local.obj").string() + "'");
    run_ok(motex_exe() + " export-base '" + mtex + "' --space world -o '" + (dir / "world.obj").string() + "'");
    const MeshSequence local = read_pc2((dir / "local.pc2").string(), (dir / "local.obj").string());
    const MeshSequence world = read_pc2((dir / "world.pc2").string(), (dir / "world.obj").string());
    check_local_is_inverse_of_world(local, world, m);
    CHECK(read_bytes(dir / "default.pc2") == read_bytes(dir / "local.pc2"));   // local is the default
    // OBJ frames follow the same rule.
    run_ok(motex_exe() + " synth '" + mtex + "' --seed 4 -n 200 -o '" + (dir / "frames").string() + "/'");
    const MeshSequence frames = read_obj_sequence((dir / "frames").string());
    CHECK(frames.positions == local.positions);
    const auto bad =
        test::run(motex_exe() + " synth '" + mtex + "' -n 2 --space object -o '" + (dir / "x.pc2").string() + "'");
    CHECK(bad.status == 2);
    CHECK(bad.output.find("--space") != std::string::npos);

    // World space is what the texture (and every stream) plays.
    const auto tex = MotionTexture::open(mtex);
    const MeshSequence base_world = read_obj_text(test::read_text(dir / "world.obj"), "world.obj");
    CHECK(std::equal(base_world.positions.begin(), base_world.positions.end(), tex->frame(0)));
    const MeshSequence base_local = read_obj_text(test::read_text(dir / "local.obj"), "local.obj");
    MeshSequence one_world = base_world;
    check_local_is_inverse_of_world(base_local, one_world, m);

    // info names the matrix.
    const auto info = run_ok(motex_exe() + " info '" + mtex + "'");
    CHECK(info.output.find("node transform (world matrix") != std::string::npos);
    const auto json = nlohmann::json::parse(run_ok(motex_exe() + " info '" + mtex + "' --json").output);
    CHECK(json["node_transform"].get<std::vector<double>>() == std::vector<double>(m.begin(), m.end()));
}

TEST_CASE("local space: the morph-sphere's x100 node is left out of its local PC2 and base", "[node_transform]") {
    const auto gltf = test::require_shared_data("morph-sphere") / "gltf" / "AnimatedMorphSphere.gltf";
    test::TempDir dir("sphere-local");
    const fs::path mtex = dir / "sphere.mtex";
    write_bytes(mtex, test::shared_mtex_bytes(gltf));
    const auto tex = MotionTexture::open(mtex.string());
    REQUIRE(tex->node_transform().size() == 16);
    const NodeMatrix m = node_matrix(tex->node_transform());
    for (const char* space : {"local", "world"}) {
        run_ok(motex_exe() + " synth '" + mtex.string() + "' --seed 2 -n 150 --space " + space + " -o '" +
               (dir / (std::string(space) + ".pc2")).string() + "'");
        run_ok(motex_exe() + " export-base '" + mtex.string() + "' --space " + space + " -o '" +
               (dir / (std::string(space) + ".obj")).string() + "'");
    }
    const MeshSequence local = read_pc2((dir / "local.pc2").string(), (dir / "local.obj").string());
    const MeshSequence world = read_pc2((dir / "world.pc2").string(), (dir / "world.obj").string());
    check_local_is_inverse_of_world(local, world, m);
    // The local base has the accessor's size, the world one 100 times it.
    const MeshSequence base = read_obj_text(test::read_text(dir / "local.obj"), "local.obj");
    const MeshSequence base_world = read_obj_text(test::read_text(dir / "world.obj"), "world.obj");
    CHECK(double(bounds(base_world).diagonal()) == Approx(100 * double(bounds(base).diagonal())).epsilon(1e-4));
}

TEST_CASE("export-base: an OBJ with vt per vertex for a texture with UVs", "[node_transform]") {
    const auto tex = test::build_in_memory(fuzz::tiny_textured_sequence(24));
    REQUIRE(tex->uv0().size() == 2 * size_t(tex->vertex_count()));
    const std::string text = base_obj_text(*tex);
    std::istringstream in(text);
    std::string line;
    std::vector<float> vt;
    size_t faces = 0;
    while (std::getline(in, line)) {
        if (line.rfind("vt ", 0) == 0) {
            float u, v;
            REQUIRE(std::sscanf(line.c_str(), "vt %f %f", &u, &v) == 2);
            vt.insert(vt.end(), {u, v});
        } else if (line.rfind("f ", 0) == 0) {
            unsigned a, ta, b, tb, c, tc;
            REQUIRE(std::sscanf(line.c_str(), "f %u/%u %u/%u %u/%u", &a, &ta, &b, &tb, &c, &tc) == 6);
            CHECK((a == ta && b == tb && c == tc));   // vertex i's UV is vt i
            CHECK(a - 1 == tex->triangles()[3 * faces]);
            ++faces;
        }
    }
    CHECK(faces == tex->triangles().size() / 3);
    REQUIRE(vt.size() == tex->uv0().size());
    for (size_t i = 0; i < vt.size(); i += 2) {
        CHECK(vt[i] == tex->uv0()[i]);
        CHECK(vt[i + 1] == Approx(1 - tex->uv0()[i + 1]).margin(1e-7));   // OBJ's v is up
    }
    // The reader sees the same vertices and faces.
    const MeshSequence back = read_obj_text(text, "base.obj");
    CHECK(back.vertex_count == tex->vertex_count());
    CHECK(std::equal(back.positions.begin(), back.positions.end(), tex->frame(0)));
    // Without UVs, no vt and plain faces.
    const std::string plain = base_obj_text(*test::demo_texture("flag"));
    CHECK(plain.find("\nvt ") == std::string::npos);
    CHECK(plain.find("No UVs") != std::string::npos);
}

TEST_CASE("export-base: the GLB has the local mesh, UVs, material and the node matrix, and passes the glTF-Validator",
          "[node_transform][node]") {
    test::TempDir dir("base-glb");
    const NodeMatrix m = trs();
    const std::string mtex = (dir / "moved.mtex").string();
    run_ok(motex_exe() + " build '" + transformed_source(dir, m).string() + "' -o '" + mtex + "' -q --grid-error 0");
    const fs::path glb = dir / "base.glb", glb_world = dir / "world.glb";
    const auto said = run_ok(motex_exe() + " export-base '" + mtex + "' -o '" + glb.string() + "'");
    CHECK(said.output.find("starts at frame 0, one sample per frame, at 30 fps") != std::string::npos);
    CHECK(said.output.find("Forward +Z, Up -Y") != std::string::npos);
    run_ok(motex_exe() + " export-base '" + mtex + "' --space world -o '" + glb_world.string() + "'");
    const auto tex = MotionTexture::open(mtex);

    const test::Glb g = test::split_glb(read_bytes(glb));
    CHECK(g.json["nodes"][0]["matrix"].get<std::vector<double>>() == std::vector<double>(m.begin(), m.end()));
    CHECK_FALSE(g.json.contains("animations"));
    const auto& prim = g.json["meshes"][0]["primitives"][0];
    CHECK_FALSE(prim.contains("targets"));
    CHECK(prim["attributes"].contains("TEXCOORD_0"));
    CHECK(g.json["materials"][0] == tex->material()["material"]);
    CHECK(g.json["images"].size() == tex->material_images().size());
    // POSITION is source frame 0 in local space: m x it = the texture's frame 0.
    const auto& acc = g.json["accessors"][prim["attributes"]["POSITION"].get<size_t>()];
    const auto& view = g.json["bufferViews"][acc["bufferView"].get<size_t>()];
    std::vector<float> p(size_t(tex->vertex_count()) * 3);
    std::memcpy(p.data(), g.bin.data() + view.value("byteOffset", size_t(0)), p.size() * 4);
    transform_points(m, p);
    for (size_t i = 0; i < p.size(); ++i) CHECK(p[i] == Approx(tex->frame(0)[i]).margin(1e-5));
    // World space: no matrix on the node.
    CHECK_FALSE(test::split_glb(read_bytes(glb_world)).json["nodes"][0].contains("matrix"));

    const fs::path validator = ::motex::test::source_dir() / "tests" / "node" / "node_modules" / "gltf-validator";
    if (!fs::exists(validator)) test::skip_missing(validator);
    for (const fs::path& f : {glb, glb_world}) {
        const auto r = test::run("node '" + (::motex::test::source_dir() / "tests" / "gltf_validate.mjs").string() +
                                 "' '" + f.string() + "'");
        INFO(r.output);
        CHECK(r.status == 0);
        CHECK(r.output.find(" 0 errors") != std::string::npos);
    }
}

TEST_CASE("export-base: an unknown output extension is refused, naming .obj and .glb", "[node_transform]") {
    test::TempDir dir("base-ext");
    const std::string mtex = (dir / "flag.mtex").string();
    write_bytes(mtex, test::demo_mtex_bytes("flag"));
    for (const char* out : {"base.fbx", "base.gltf", "base"}) {
        const auto r = test::run(motex_exe() + " export-base '" + mtex + "' -o '" + (dir / out).string() + "'");
        INFO(r.output);
        CHECK(r.status == 2);
        CHECK(r.output.find("(supported: .obj, .glb)") != std::string::npos);
        CHECK_FALSE(fs::exists(dir / out));
    }
    const auto bad_space =
        test::run(motex_exe() + " export-base '" + mtex + "' --space model -o '" + (dir / "base.obj").string() + "'");
    CHECK(bad_space.status == 2);
    // The library function says the same.
    try {
        write_base_mesh(*MotionTexture::open(mtex), (dir / "x.stl").string());
        FAIL("no UsageError");
    } catch (const UsageError& e) {
        CHECK(std::string(e.what()).find("unsupported base mesh extension '.stl' (supported: .obj, .glb)") !=
              std::string::npos);
    }
}
