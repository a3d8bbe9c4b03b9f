// Writes the seed corpora of the fuzz targets into DIR/<target>/ (fuzz/make-seeds.sh runs it
// and adds the tar seeds): small valid inputs made by the project's own writers from
// fuzz/tiny_mesh.h, so that fuzzing starts deep inside each format.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "core/offline/build.h"
#include "core/runtime/cursor.h"
#include "core/io/gltf_morph.h"
#include "fuzz/tiny_textured.h"
#include "core/io/obj_sequence.h"
#include "core/io/pc2.h"
#include "core/runtime/motion_texture.h"
#include "core/offline/mtex_file.h"
#include "core/runtime/player.h"
#include "fuzz/tiny_mesh.h"
#include "proto/hello.h"
#include "proto/stream.h"
#include "proto/weights.h"
#include "server/streaming.h"

namespace fs = std::filesystem;
using namespace motex;

namespace {

fs::path root;

void put(const std::string& target, const std::string& name, std::span<const uint8_t> bytes) {
    fs::create_directories(root / target);
    std::ofstream(root / target / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}
void put(const std::string& target, const std::string& name, const std::string& text) {
    put(target, name, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

// A stream as motexd sends it (STREAM.md): preamble, HELLO, frames with a CURSOR, END.
std::vector<uint8_t> stream(std::shared_ptr<const MotionTexture> tex, bool delta, int frames) {
    auto cache = std::make_shared<MorphCache>();
    Player p(tex, cache, 7);
    p.set_delta_frames(delta);
    nlohmann::json hello = {{"proto", 1},
                            {"texture", "tiny"},
                            {"version", tex->version()},
                            {"frames", tex->frame_count()},
                            {"vertices", tex->vertex_count()},
                            {"fps", 30},
                            {"seed", "7"},
                            {"start_index", 0}};
    hello["encoding"] = delta ? proto::kEncodingDelta : proto::kEncodingDraco;
    if (delta) hello["grid"] = tex->grid().to_json();
    std::vector<uint8_t> out;
    proto::append_preamble(out);
    proto::append_hello(out, hello.dump());
    for (int i = 0; i < frames; ++i) {
        const PlayedFrame& f = p.next();
        const auto payload = !delta ? f.encoded : (f.grid_delta.empty() ? f.grid_key : f.grid_delta);
        proto::FrameHeader h = server::frame_header(f);
        if (delta && f.grid_delta.empty()) h.flags = (h.flags & ~proto::kFlagGridDelta) | proto::kFlagGridKey;
        proto::append_frame(out, h, payload);
        if (i == frames / 2) proto::append_cursor(out, p.cursor().index, encode_cursor(p.cursor()));
    }
    proto::append_end(out, proto::end_json(proto::kEndComplete, encode_cursor(p.cursor()), p.cursor().index));
    return out;
}

// fuzz_weights' input (fuzz_weights.cpp): piece byte, u32 LE basis length, the basis stream as
// GET /v1/textures/{id}/basis sends it, then an encoding=weights stream of `frames` frames.
std::vector<uint8_t> weights_input(std::shared_ptr<const MotionTexture> tex, int frames, uint8_t piece) {
    proto::Hello bh;
    bh.texture = "tiny";
    bh.version = tex->version();
    bh.frames = tex->frame_count();
    bh.vertices = tex->vertex_count();
    bh.count = tex->frame_count();
    bh.basis_stream = true;
    bh.precision = "stored";
    std::vector<uint8_t> basis;
    proto::append_preamble(basis);
    proto::append_hello(basis, bh.dump());
    for (uint32_t f = 0; f < tex->frame_count(); ++f) {
        proto::FrameHeader h;
        h.index = f;
        h.source_frame = f;
        proto::append_frame(basis, h, tex->encoded_frame(f));
    }
    proto::append_end(basis, proto::end_json(proto::kEndComplete, "", tex->frame_count()));

    auto cache = std::make_shared<MorphCache>();
    Player p(tex, cache, 11);
    p.set_frame_data(false);   // terms only, as motexd plays encoding=weights
    proto::Hello wh = bh;
    wh.basis_stream = false;
    wh.precision.reset();
    wh.count.reset();
    wh.seed = 11;
    wh.encoding = proto::kEncodingWeights;
    wh.basis = proto::BasisRef{"/v1/textures/tiny/basis?version=" + tex->version(), tex->version(), tex->frame_count()};
    std::vector<uint8_t> out = {piece, 0, 0, 0, 0};
    const uint32_t n = uint32_t(basis.size());
    std::memcpy(out.data() + 1, &n, 4);
    out.insert(out.end(), basis.begin(), basis.end());
    proto::append_preamble(out);
    proto::append_hello(out, wh.dump());
    for (int i = 0; i < frames; ++i) {
        const PlayedFrame& f = p.next();
        proto::append_weights_frame(out, server::frame_header(f), f.terms);
    }
    proto::append_end(out, proto::end_json(proto::kEndComplete, encode_cursor(p.cursor()), p.cursor().index));
    return out;
}

}   // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::cerr << "usage: fuzz_make_seeds DIR\n";
        return 2;
    }
    root = argv[1];
    const MeshSequence seq = fuzz::tiny_sequence(24);
    BuildParams params;
    const auto mtex = serialize_mtex(build_texture(seq, params));
    put("mtex_open", "tiny.mtex", mtex);
    params.grid_error = 0;
    put("mtex_open", "tiny-no-grid.mtex", serialize_mtex(build_texture(fuzz::tiny_sequence(12), params)));
    // A glTF source's surface: sections UV0, MATL, MIMG (issue 12).
    put("mtex_open", "tiny-textured.mtex", serialize_mtex(build_texture(fuzz::tiny_textured_sequence(12), params)));
    // A glTF source's node transform: section XFRM (issue 16).
    {
        MeshSequence moved = fuzz::tiny_sequence(12);
        moved.node_transform = NodeMatrix{0, 2, 0, 0, -2, 0, 0, 0, 0, 0, 0.5, 0, 1, -1, 3, 1};
        transform_points(*moved.node_transform, moved.positions);
        put("mtex_open", "tiny-moved.mtex", serialize_mtex(build_texture(moved, params)));
    }

    auto tex = MotionTexture::from_bytes(mtex, "tiny.mtex");
    {
        auto cache = std::make_shared<MorphCache>();
        Player p(tex, cache, 3);
        for (int i = 0; i < 40; ++i) {
            if (i % 13 == 0) put("cursor", "cursor-" + std::to_string(i), encode_cursor(p.cursor()));
            (void)p.next();
        }
        put("cursor", "forged-pending",
            std::string("!\x01\x05\x00\x03\x00\x00\x00\x00\x00\x04\x00\x00\x09\x00\x00\x00", 17));
    }
    put("stream", "draco.mtxs", stream(tex, false, 12));
    put("stream", "delta.mtxs", stream(tex, true, 12));
    // Enough frames that the player's transitions give blend / spline terms (2..4 of them).
    put("weights", "basis-weights.bin", weights_input(tex, 60, 255));
    put("weights", "basis-weights-pieces.bin", weights_input(tex, 8, 0));

    const auto obj_dir = root / "obj-frames";
    write_obj_sequence(fuzz::tiny_sequence(3), obj_dir.string());
    for (const auto& e : fs::directory_iterator(obj_dir)) {
        fs::create_directories(root / "obj");
        fs::copy_file(e.path(), root / "obj" / e.path().filename(), fs::copy_options::overwrite_existing);
    }
    put("pc2", "tiny.pc2", pc2_bytes(fuzz::tiny_sequence(6)));
    put("gltf", "tiny.glb", glb_bytes(fuzz::tiny_sequence(6)));
    put("gltf", "tiny-textured.glb", glb_bytes(fuzz::tiny_textured_sequence(6)));
    for (const char* q : {"n=10&seed=42&format=pc2", "fps=29.97&encoding=delta", "cursor=AAAA&n=1&n=2",
                          "seed=18446744073709551615&fps=1e3", "format=glb&n=-1&x=%41%00%zz"})
        put("query", std::string("q") + std::to_string(std::hash<std::string>{}(q) % 100000), std::string(q));
    // Range headers after an 8-byte body length and a max_ranges byte (fuzz_ranges.cpp).
    int k = 0;
    for (const char* h : {"bytes=0-99", "bytes=100-,-50", "bytes=0-0,2-2,1-1,5-", "items=0-5", "bytes=99999999999-"}) {
        std::string in(9, '\0');
        const uint64_t length = 26000;
        std::memcpy(in.data(), &length, 8);
        in[8] = 16;
        put("ranges", "range-" + std::to_string(k++), in + h);
    }
    return 0;
}
