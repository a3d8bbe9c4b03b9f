// The base mesh of a PC2 (core/io/base_mesh.h, `motex export-base`): it reads back as the
// texture's faces and source frame in vertex order, a synthesized PC2 applies to it, and for a
// glTF source it is in the same space as the PC2 (local by default: tests/test_node_transform.cpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/format/error.h"
#include "core/io/base_mesh.h"
#include "core/io/load_animation.h"
#include "core/io/obj_sequence.h"
#include "core/io/pc2.h"
#include "tests/test_support.h"

using namespace motex;

TEST_CASE("base mesh: the OBJ reads back as the texture's faces and frame, vertex order kept") {
    const auto tex = test::demo_texture("drape");
    for (const uint32_t frame : {0u, tex->frame_count() - 1}) {
        const MeshSequence back = read_obj_text(base_obj_text(*tex, frame), "base.obj");
        REQUIRE(back.vertex_count == tex->vertex_count());
        CHECK(
            std::equal(back.triangles.begin(), back.triangles.end(), tex->triangles().begin(), tex->triangles().end()));
        // %.9g round-trips every float exactly.
        CHECK(std::equal(back.positions.begin(), back.positions.end(), tex->frame(frame)));
    }
    CHECK_THROWS_AS(base_obj_text(*tex, tex->frame_count()), UsageError);
}

TEST_CASE("base mesh: motex export-base writes the mesh a synthesized PC2 applies to") {
    test::TempDir dir("base-mesh");
    const std::string motex = test::binary("motex").string();
    REQUIRE(test::run(motex + " demo flag -o " + (dir / "flag").string()).status == 0);
    REQUIRE(test::run(motex + " build " + (dir / "flag").string() + " -o " + (dir / "flag.mtex").string()).status == 0);
    REQUIRE(
        test::run(motex + " synth " + (dir / "flag.mtex").string() + " --seed 3 -n 90 -o " + (dir / "out.pc2").string())
            .status == 0);
    const auto r =
        test::run(motex + " export-base " + (dir / "flag.mtex").string() + " -o " + (dir / "base.obj").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("no UVs") != std::string::npos);
    // read_pc2 refuses a topology whose vertex count differs from the cache's.
    const MeshSequence played = read_pc2((dir / "out.pc2").string(), (dir / "base.obj").string());
    CHECK(played.frame_count == 90);
    const auto tex = MotionTexture::open((dir / "flag.mtex").string());
    CHECK(played.triangles == std::vector<uint32_t>(tex->triangles().begin(), tex->triangles().end()));
    const std::string text = test::read_text(dir / "base.obj");
    CHECK(text.find("start 0, sample rate 1") != std::string::npos);

    const auto bad = test::run(motex + " export-base " + (dir / "flag.mtex").string() + " --frame 120 -o " +
                               (dir / "x.obj").string());
    CHECK(bad.status == 1);
    CHECK(bad.output.find("--frame 120 is not a source frame") != std::string::npos);
    const auto missing =
        test::run(motex + " export-base " + (dir / "none.mtex").string() + " -o " + (dir / "x.obj").string());
    CHECK(missing.status == 1);
    CHECK(missing.output.find("none.mtex") != std::string::npos);
}

TEST_CASE(
    "base mesh: a glTF source's node transform is on the object in local space, in the points in world space "
    "(morph-sphere)") {
    const auto gltf = test::require_shared_data("morph-sphere") / "gltf" / "AnimatedMorphSphere.gltf";
    // The case this documents: the node scales its mesh by 100 (README "Blender", issue 16).
    const auto doc = nlohmann::json::parse(test::read_text(gltf));
    REQUIRE(doc["nodes"][0]["scale"][0].get<double>() == 100.0);
    const MeshSequence seq = load_animation(gltf.string(), {});
    const auto tex = MotionTexture::from_bytes(test::shared_mtex_bytes(gltf), "morph-sphere.mtex");
    // World space: the texture's frames (what motexd streams) and `--space world` exports.
    const MeshSequence world = read_obj_text(base_obj_text(*tex, 0, ExportSpace::World), "base.obj");
    CHECK(std::equal(world.positions.begin(), world.positions.end(), seq.frame(0)));
    // Local space (the default): the accessor's bounds, those of the mesh data a glTF importer
    // creates under the object that carries the x100 node.
    const MeshSequence local = read_obj_text(base_obj_text(*tex, 0), "base.obj");
    const auto& accessor = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>()];
    double raw = 0;
    for (int i = 0; i < 3; ++i) {
        const double e = accessor["max"][i].get<double>() - accessor["min"][i].get<double>();
        raw += e * e;
    }
    CHECK(double(bounds(world).diagonal()) == Approx(100 * std::sqrt(raw)).epsilon(1e-3));
    CHECK(double(bounds(local).diagonal()) == Approx(std::sqrt(raw)).epsilon(1e-3));
}
