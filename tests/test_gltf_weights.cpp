// The GLB weights writer (core/io/gltf_weights_writer.h) and `motex synth -o x.glb [--loop]`:
// the real CLI, the Khronos glTF-Validator and three.js' GLTFLoader under Node, tinygltf read-back.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/format/error.h"
#include "core/io/gltf_morph.h"
#include "core/io/gltf_weights_writer.h"
#include "core/io/load_animation.h"
#include "core/runtime/frame_terms.h"
#include "core/runtime/player.h"
#include "core/offline/mesh_sequence.h"
#include "core/runtime/motion_texture.h"
#include "tests/glb_chunks.h"
#include "tests/test_support.h"

using namespace motex;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = ::motex::test::source_dir();

// The demo flag's texture as a .mtex file in `dir` (the bytes of the in-memory build).
fs::path flag_mtex(const test::TempDir& dir) {
    auto tex = test::demo_texture("flag");
    const fs::path p = dir / "flag.mtex";
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(tex->bytes().data()), std::streamsize(tex->bytes().size()));
    return p;
}

std::string motex_cmd() { return "'" + test::binary("motex").string() + "'"; }

void synth(const fs::path& mtex, const std::string& args, const fs::path& out) {
    const auto r = test::run(motex_cmd() + " synth '" + mtex.string() + "' " + args + " -o '" + out.string() + "'");
    INFO(r.output);
    REQUIRE(r.status == 0);
}

// The JSON chunk and BIN chunk of a GLB.
using test::Glb;
Glb split(const std::vector<uint8_t>& b) { return test::split_glb(b); }
std::vector<uint8_t> read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Non-zero weights per key of the (sparse) weights output, from the bytes.
std::vector<int> nonzero_per_key(const Glb& g, size_t keys, size_t targets) {
    const auto& out = g.json["accessors"][size_t(g.json["animations"][0]["samplers"][0]["output"])];
    std::vector<int> per(keys, 0);
    if (!out.contains("sparse")) return per;
    const auto& views = g.json["bufferViews"];
    const size_t n = out["sparse"]["count"];
    const size_t iv = views[size_t(out["sparse"]["indices"]["bufferView"])]["byteOffset"];
    const size_t vv = views[size_t(out["sparse"]["values"]["bufferView"])]["byteOffset"];
    uint32_t prev = 0;
    for (size_t i = 0; i < n; ++i) {
        uint32_t at;
        float w;
        std::memcpy(&at, g.bin.data() + iv + 4 * i, 4);
        std::memcpy(&w, g.bin.data() + vv + 4 * i, 4);
        CHECK((i == 0 || at > prev));   // strictly increasing, as glTF requires
        prev = at;
        CHECK(w != 0);
        ++per[at / targets];
    }
    return per;
}

// Positions of a PC2 (header: "POINTCACHE2\0", version, points, start, rate, samples); no faces.
MeshSequence read_pc2_positions(const fs::path& p) {
    const std::vector<uint8_t> b = read_bytes(p);
    REQUIRE(b.size() >= 32);
    int32_t points, samples;
    std::memcpy(&points, b.data() + 16, 4);
    std::memcpy(&samples, b.data() + 28, 4);
    MeshSequence s;
    s.vertex_count = uint32_t(points);
    s.frame_count = uint32_t(samples);
    REQUIRE(b.size() == 32 + size_t(points) * size_t(samples) * 12);
    s.positions.resize(size_t(points) * size_t(samples) * 3);
    std::memcpy(s.positions.data(), b.data() + 32, s.positions.size() * 4);
    return s;
}

float diagonal_of(const MotionTexture& tex) {
    MeshSequence s;
    s.vertex_count = tex.vertex_count();
    s.frame_count = tex.frame_count();
    s.positions.assign(tex.positions().begin(), tex.positions().end());
    return bounds(s).diagonal();
}

float max_frame_diff(const MeshSequence& a, uint32_t fa, const MeshSequence& b, uint32_t fb) {
    float d = 0;
    for (size_t i = 0; i < a.floats_per_frame(); ++i) d = std::max(d, std::fabs(a.frame(fa)[i] - b.frame(fb)[i]));
    return d;
}

}   // namespace

TEST_CASE("synth -o x.glb: 2,000 frames read back equal synth's PC2 at keys 0, 1, 999, 1999", "[gltf_weights]") {
    test::TempDir tmp("glb-weights");
    const fs::path mtex = flag_mtex(tmp);
    auto tex = MotionTexture::open(mtex.string());
    synth(mtex, "-n 2000 --seed 3", tmp / "out.glb");
    synth(mtex, "-n 2000 --seed 3", tmp / "out.pc2");

    const Glb g = split(read_bytes(tmp / "out.glb"));
    const size_t targets = tex->frame_count() - 1;
    const auto& prim = g.json["meshes"][0]["primitives"][0];
    CHECK(prim["targets"].size() == targets);   // one per source frame but the base, whatever N
    REQUIRE(prim["targets"][0].contains("NORMAL"));
    // Normal targets are int8 (KHR_mesh_quantization), 4 bytes per vertex; positions float.
    const auto& normal = g.json["accessors"][size_t(prim["targets"][0]["NORMAL"])];
    CHECK(normal["componentType"] == 5120);
    CHECK(normal["normalized"] == true);
    CHECK(g.json["bufferViews"][size_t(normal["bufferView"])]["byteStride"] == 4);
    CHECK(g.json["accessors"][size_t(prim["targets"][0]["POSITION"])]["componentType"] == 5126);
    CHECK(g.json["extensionsRequired"] == nlohmann::json::array({"KHR_mesh_quantization"}));
    CHECK(prim["attributes"].contains("NORMAL"));
    CHECK(g.json["meshes"][0]["extras"]["targetNames"][0] == "frame_1");
    const auto& sampler = g.json["animations"][0]["samplers"][0];
    CHECK(sampler["interpolation"] == "LINEAR");
    CHECK(g.json["accessors"][size_t(sampler["input"])]["count"] == 2000);
    const std::vector<int> per = nonzero_per_key(g, 2000, targets);
    CHECK(*std::max_element(per.begin(), per.end()) <= 4);
    CHECK(std::count_if(per.begin(), per.end(), [](int c) { return c >= 2; }) > 0);   // transitions were played
    // Size grows with the clip: about (targets + 1) x vertices x 16 bytes, not with 2,000 frames.
    CHECK(fs::file_size(tmp / "out.glb") < (targets + 2) * tex->vertex_count() * 16 + 2000 * 40 + 100000);

    // tinygltf read-back (core/io/gltf_morph.cpp), sampled at k / fps: the morph evaluated at each key.
    const MeshSequence glb = read_gltf_morph((tmp / "out.glb").string(), tex->fps());
    const MeshSequence pc2 = read_pc2_positions(tmp / "out.pc2");
    REQUIRE(glb.frame_count == 2000);
    REQUIRE(pc2.frame_count == 2000);
    const float tolerance = 1e-6f * diagonal_of(*tex);
    for (uint32_t k : {0u, 1u, 999u, 1999u}) {
        INFO("key " << k);
        CHECK(max_frame_diff(glb, k, pc2, k) <= tolerance);
    }
    // And every other key, which is where transitions' frames are.
    float worst = 0;
    for (uint32_t k = 0; k < 2000; ++k) worst = std::max(worst, max_frame_diff(glb, k, pc2, k));
    CHECK(worst <= tolerance);
}

TEST_CASE("synth -o x.glb of 2,000 frames passes the Khronos glTF-Validator with 0 errors (pdance: <= 6 MB)",
          "[gltf_weights][node]") {
    const fs::path validator = kSource / "tests" / "node" / "node_modules" / "gltf-validator";
    if (!fs::exists(validator)) test::skip_missing(validator);
    test::TempDir tmp("glb-weights-validate");
    const fs::path mtex = flag_mtex(tmp);
    synth(mtex, "-n 2000 --seed 3", tmp / "out.glb");
    synth(mtex, "-n 300 --seed 4 --no-normals --loop", tmp / "loop.glb");
    std::vector<std::string> files = {"out.glb", "loop.glb"};
    // The figure: 2,000 pdance frames with normals in at most 6 MB.
    if (const auto pdance = test::shared_data("pdance")) {
        const auto r =
            test::run(motex_cmd() + " build '" + pdance->string() + "' -o '" + (tmp / "pdance.mtex").string() + "'");
        INFO(r.output);
        REQUIRE(r.status == 0);
        synth(tmp / "pdance.mtex", "-n 2000 --seed 1", tmp / "pdance.glb");
        CHECK(fs::file_size(tmp / "pdance.glb") <= 6000000);
        files.push_back("pdance.glb");
    }
    for (const std::string& f : files) {
        const auto r =
            test::run("node '" + (kSource / "tests" / "gltf_validate.mjs").string() + "' '" + (tmp / f).string() + "'");
        INFO(r.output);
        CHECK(r.status == 0);
        CHECK(r.output.find(" 0 errors, 0 warnings") != std::string::npos);
    }
}

TEST_CASE("three.js GLTFLoader under Node reads synth's GLB: morph targets and duration", "[gltf_weights][node]") {
    const fs::path three = kSource / "tests" / "node" / "node_modules" / "three";
    if (!fs::exists(three)) test::skip_missing(three);
    test::TempDir tmp("glb-weights-three");
    const fs::path mtex = flag_mtex(tmp);
    auto tex = MotionTexture::open(mtex.string());
    synth(mtex, "-n 2000 --seed 3", tmp / "out.glb");
    const double duration = double(float(1999.0 / double(tex->fps())));
    const auto r = test::run("node '" + (kSource / "tests" / "node" / "three_glb.mjs").string() + "' '" +
                             (tmp / "out.glb").string() + "' --targets " + std::to_string(tex->frame_count() - 1) +
                             " --duration " + std::to_string(duration));
    INFO(r.output);
    CHECK(r.status == 0);
    const auto j = nlohmann::json::parse(r.output.substr(0, r.output.find('\n')));
    CHECK(j["keys"] == 2000);
    CHECK(j["normal_targets"] == tex->frame_count() - 1);
    CHECK(j["vertices"] == tex->vertex_count());
}

TEST_CASE("synth --loop -n N: exactly N frames, the frame after the last is the first, or an error naming N that work",
          "[gltf_weights][loop]") {
    test::TempDir tmp("glb-weights-loop");
    const fs::path mtex = flag_mtex(tmp);
    auto loop_synth = [&](const std::string& seed, size_t n) {
        return test::run(motex_cmd() + " synth '" + mtex.string() + "' -n " + std::to_string(n) + " --seed " + seed +
                         " --loop --print-cursor -q -o '" + (tmp / "loop.pc2").string() + "'");
    };
    size_t exact = 0;
    for (const char* seed : {"1", "4", "9", "12"}) {
        INFO("seed " << seed);
        size_t n = 300;
        auto r = loop_synth(seed, n);
        INFO(r.output);
        if (r.status != 0) {
            // No transition fits 300: the error names lengths that do, and the first works.
            const size_t at = r.output.find("; -n ");
            REQUIRE(at != std::string::npos);
            CHECK_THAT(r.output, Catch::Contains("exactly 300 frames") && Catch::Contains("does"));
            n = std::stoul(r.output.substr(at + 5));
            r = loop_synth(seed, n);
            INFO(r.output);
            REQUIRE(r.status == 0);
        } else {
            ++exact;
        }
        std::string text = r.output;
        while (!text.empty() && text.back() == '\n') text.pop_back();
        const std::string cursor = text.substr(text.find_last_of('\n') + 1);
        synth(mtex, "-n " + std::to_string(n) + " --seed " + seed, tmp / "plain.pc2");
        synth(mtex, "-n 2 --cursor '" + cursor + "'", tmp / "next.pc2");
        const MeshSequence loop = read_pc2_positions(tmp / "loop.pc2");
        const MeshSequence plain = read_pc2_positions(tmp / "plain.pc2");
        const MeshSequence next = read_pc2_positions(tmp / "next.pc2");
        CHECK(loop.frame_count == n);                    // exactly what was asked
        CHECK(max_frame_diff(loop, 0, plain, 0) == 0);   // the same start as without --loop
        CHECK(max_frame_diff(next, 0, loop, 0) == 0);    // the cursor after the last frame plays frame 0
        CHECK(max_frame_diff(next, 1, loop, 1) == 0);    // and then frame 1
        // Before the loop point (at most one on-demand transition from the end) the plain walk.
        CHECK(max_frame_diff(loop, uint32_t(n - 66), plain, uint32_t(n - 66)) == 0);
    }
    CHECK(exact >= 2);   // 300 itself loops for most of these seeds (4, 9, 12 today)
    // A length no transition can make is refused, not written short or long.
    const auto r = loop_synth("1", 2);
    CHECK(r.status == 1);
    CHECK_THAT(r.output, Catch::Contains("--loop: no transition into the first frame") && Catch::Contains("-n "));
}

TEST_CASE("weights_glb refuses what three.js cannot draw and malformed terms, with a clear error", "[gltf_weights]") {
    // A triangle moving over `frames` source frames.
    auto basis_of = [](uint32_t frames, std::vector<float>& pos, std::vector<uint32_t>& tris) {
        pos.clear();
        for (uint32_t f = 0; f < frames; ++f)
            for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, float(f) * 1e-3f}) pos.push_back(v);
        tris = {0, 1, 2};
        GlbBasis b;
        b.positions = pos.data();
        b.frame_count = frames;
        b.vertex_count = 3;
        b.triangles = tris;
        b.name = "tri";
        return b;
    };
    std::vector<float> pos;
    std::vector<uint32_t> tris;
    const std::vector<FrameTerms> one = {FrameTerms::source(0)};
    const GlbBasis big = basis_of(kMaxGlbSourceFrames + 1, pos, tris);
    try {
        weights_glb(big, one);
        FAIL("no error");
    } catch (const UsageError& e) {
        CHECK_THAT(e.what(),
                   Catch::Contains("2049 source frames") && Catch::Contains("2048") && Catch::Contains("three.js"));
    }
    const GlbBasis small = basis_of(5, pos, tris);
    CHECK_NOTHROW(weights_glb(basis_of(kMaxGlbSourceFrames, pos, tris), one));
    const GlbBasis b5 = basis_of(5, pos, tris);
    FrameTerms bad = FrameTerms::source(7);
    CHECK_THROWS_WITH(weights_glb(b5, std::vector<FrameTerms>{FrameTerms::source(0), bad}),
                      Catch::Contains("output frame 1") && Catch::Contains("out of range"));
    FrameTerms unsorted;
    unsorted.term[0] = {3, 0.5f};
    unsorted.term[1] = {1, 0.5f};
    unsorted.count = 2;
    CHECK_THROWS_WITH(weights_glb(b5, std::vector<FrameTerms>{unsorted}), Catch::Contains("ascending"));
    CHECK_THROWS_WITH(weights_glb(b5, std::vector<FrameTerms>{FrameTerms{}}), Catch::Contains("0 terms"));
    // A weight the writer's scale (up to 2) could overflow to infinity.
    FrameTerms huge = FrameTerms::source(2);
    huge.term[0].weight = 1e31f;
    CHECK_THROWS_WITH(weights_glb(b5, std::vector<FrameTerms>{huge}), Catch::Contains("over 1e30"));
    CHECK_THROWS_AS(weights_glb(b5, std::span<const FrameTerms>{}), UsageError);
    (void)small;
}

TEST_CASE("weights_glb: sparse and dense weights decode to the same frames, a blend of terms is their weighted sum",
          "[gltf_weights]") {
    auto tex = test::demo_texture("tree");
    std::vector<FrameTerms> frames;
    for (uint32_t f = 0; f < 10; ++f) frames.push_back(FrameTerms::source(f));
    FrameTerms mix;
    mix.term[0] = {0, 0.25f};
    mix.term[1] = {5, 0.5f};
    mix.term[2] = {9, 1.5f};
    mix.term[3] = {12, -1.25f};
    mix.count = 4;
    frames.push_back(mix);
    test::TempDir tmp("glb-weights-dense");
    GlbOptions dense;
    dense.sparse_weights = false;
    const auto a = weights_glb(*tex, frames), b = weights_glb(*tex, frames, dense);
    CHECK(a.size() < b.size());
    std::ofstream(tmp / "a.glb", std::ios::binary)
        .write(reinterpret_cast<const char*>(a.data()), std::streamsize(a.size()));
    std::ofstream(tmp / "b.glb", std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
    const MeshSequence sa = read_gltf_morph((tmp / "a.glb").string(), tex->fps());
    const MeshSequence sb = read_gltf_morph((tmp / "b.glb").string(), tex->fps());
    REQUIRE(sa.frame_count == frames.size());
    REQUIRE(sb.frame_count == frames.size());
    CHECK(sa.positions == sb.positions);
    const float tolerance = 1e-6f * diagonal_of(*tex);
    for (uint32_t f = 0; f < 10; ++f) {
        float d = 0;
        for (size_t i = 0; i < sa.floats_per_frame(); ++i)
            d = std::max(d, std::fabs(sa.frame(f)[i] - tex->frame(f)[i]));
        CHECK(d <= tolerance);
    }
    float d = 0;
    for (size_t i = 0; i < sa.floats_per_frame(); ++i) {
        double want = 0;
        for (const FrameTerm& t : mix) want += double(t.weight) * tex->frame(t.frame)[i];
        d = std::max(d, float(std::fabs(sa.frame(10)[i] - want)));
    }
    CHECK(d <= 4 * tolerance);
}

TEST_CASE("weights GLB of shared clips: every played frame read back equals the player's", "[gltf_weights][shared]") {
    for (const char* clip : {"pdance", "horse-gallop"}) {
        INFO(clip);
        const auto dir = test::shared_data(clip);
        if (!dir) continue;   // the demos above run regardless; absent shared data is only a WARN here
        auto tex = MotionTexture::from_bytes(test::shared_mtex_bytes(*dir), std::string(clip) + ".mtex");
        Player player(tex, std::make_shared<MorphCache>(), 5);
        const size_t n = 600, per = size_t(tex->vertex_count()) * 3;
        std::vector<FrameTerms> terms;
        std::vector<float> played(n * per);
        for (size_t k = 0; k < n; ++k) {
            const PlayedFrame& p = player.next();
            terms.push_back(p.terms);
            std::memcpy(played.data() + k * per, p.positions, per * sizeof(float));
        }
        test::TempDir tmp("glb-weights-shared");
        write_weights_glb((tmp / "x.glb").string(), *tex, terms);
        const MeshSequence back = read_gltf_morph((tmp / "x.glb").string(), tex->fps());
        REQUIRE(back.frame_count == n);
        float worst = 0;
        for (size_t i = 0; i < n * per; ++i) worst = std::max(worst, std::fabs(back.positions[i] - played[i]));
        CHECK(worst <= 1e-6f * diagonal_of(*tex));
    }
}
