// bench_compression: what each frame encoding costs and how much error it adds.
//
//   bench_compression [DATA_DIR]      (default: $MOTEX_SHARED_DATA, else ../shared/data
//                                      next to the source tree; real data is skipped if absent)
//   bench_compression --streams [DATA_DIR]
//                                     FRAME bytes on the wire per encoding (draco / delta /
//                                     weights) over 2000 played frames of every demo and shared
//                                     clip, the basis bytes and the break-even frame count
//
// For a synthetic 5000-vertex mesh and, when present, the real OBJ sequences, prints a markdown
// table: bytes per frame, bits per vertex per frame, max coordinate error relative to the
// sequence's bbox diagonal, encode / decode time per frame, for
//   raw float32, zlib float32 (libz loaded at run time: not linked into motex_core),
//   Draco sequential point cloud (what .mtex stores and the daemon streams; speed 5 unless
//   noted),
//   Draco edgebreaker mesh (positions + connectivity every frame; reorders vertices),
//   motex delta frames (`encoding=delta`, core/format/grid_codec.h): the texture is built at three grid
//   errors, then 2000 frames are played (seed 1, transitions and synthesized frames included)
//   and sent the way motexd sends them: one key frame, then a delta per frame. Bytes are the
//   Draco payloads (as for every other row); the error is the reconstructed frame against the
//   player's float frame. Encode / decode: one delta frame (frame 0 -> 1).
// Edgebreaker's error: its vertex order depends on the connectivity only, so a probe mesh with
// the same faces and positions (i, 0, 0) decodes to the permutation (x of decoded vertex j is
// its source index); each frame's decoded vertices are compared to their source vertices
// through it. "connectivity only" is the same mesh with constant positions: the part of every
// edgebreaker frame spent on faces again.
#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/offline/build.h"
#include "core/format/draco_codec.h"
#include "core/format/grid_codec.h"
#include "core/runtime/motion_texture.h"
#include "core/runtime/player.h"
#include "core/tools/demo.h"
#include "core/io/load_animation.h"
#include "core/offline/mesh_sequence.h"
#include "proto/stream.h"
#include "proto/weights.h"
#include "server/basis_body.h"

namespace fs = std::filesystem;
using namespace motex;
using Clock = std::chrono::steady_clock;

namespace {

MeshSequence synthetic_mesh() {
    // A 100 x 50 wavy tube: smooth like a real surface, 5000 vertices.
    MeshSequence s;
    s.name = "synthetic tube (5000 v)";
    const uint32_t w = 100, h = 50;
    s.vertex_count = w * h;
    s.frame_count = 8;
    for (uint32_t f = 0; f < s.frame_count; ++f)
        for (uint32_t y = 0; y < h; ++y)
            for (uint32_t x = 0; x < w; ++x) {
                const float a = 6.2831853f * float(x) / float(w), t = 0.2f * float(f);
                const float r = 0.5f + 0.05f * std::sin(3 * a + t) * std::cos(0.3f * float(y) + t);
                s.positions.insert(s.positions.end(), {r * std::cos(a), 0.04f * float(y), r * std::sin(a)});
            }
    for (uint32_t y = 0; y + 1 < h; ++y)
        for (uint32_t x = 0; x < w; ++x) {
            const uint32_t a = y * w + x, b = y * w + (x + 1) % w, c = a + w, d = b + w;
            s.triangles.insert(s.triangles.end(), {a, b, d, a, d, c});
        }
    return s;
}

struct Row {
    std::string method;
    int bits = 0;
    double bytes = 0, enc_us = 0, dec_us = 0, max_err = 0;   // bytes, times: per frame
    bool has_error = true;
};

// Best of 3 runs: the machine is shared, and the minimum is the least noisy estimate.
template <class F>
double time_us(F&& f) {
    double best = 1e300;
    for (int rep = 0; rep < 3; ++rep) {
        const auto t0 = Clock::now();
        f();
        best = std::min(best, std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    return best;
}

// zlib through dlopen: motex_core does not link it, and the bench only needs two calls.
struct Zlib {
    using Compress2 = int (*)(unsigned char*, unsigned long*, const unsigned char*, unsigned long, int);
    using Uncompress = int (*)(unsigned char*, unsigned long*, const unsigned char*, unsigned long);
    using Bound = unsigned long (*)(unsigned long);
    Compress2 compress2 = nullptr;
    Uncompress uncompress = nullptr;
    Bound bound = nullptr;
    Zlib() {
        void* h = dlopen("libz.so.1", RTLD_NOW | RTLD_LOCAL);
        if (!h) return;
        compress2 = reinterpret_cast<Compress2>(dlsym(h, "compress2"));
        uncompress = reinterpret_cast<Uncompress>(dlsym(h, "uncompress"));
        bound = reinterpret_cast<Bound>(dlsym(h, "compressBound"));
    }
    bool ok() const { return compress2 && uncompress && bound; }
};

void measure_delta(const MeshSequence& seq, std::vector<Row>& rows);

std::vector<Row> measure(const MeshSequence& seq, const Zlib& zlib) {
    const uint32_t n = seq.vertex_count, frames = seq.frame_count;
    const double diag = bounds(seq).diagonal();
    const size_t floats = size_t(n) * 3;
    std::vector<Row> rows;

    rows.push_back({"raw float32", 0, double(floats * 4), 0, 0, 0, true});

    if (zlib.ok()) {
        Row r{"zlib -6 float32", 0};
        std::vector<unsigned char> out(zlib.bound(floats * 4));
        std::vector<float> back(floats);
        for (uint32_t f = 0; f < frames; ++f) {
            unsigned long len = out.size();
            r.enc_us += time_us([&] {
                zlib.compress2(out.data(), &len, reinterpret_cast<const unsigned char*>(seq.frame(f)), floats * 4, 6);
            });
            r.bytes += double(len);
            unsigned long back_len = floats * 4;
            r.dec_us += time_us(
                [&] { zlib.uncompress(reinterpret_cast<unsigned char*>(back.data()), &back_len, out.data(), len); });
        }
        r.bytes /= frames, r.enc_us /= frames, r.dec_us /= frames;
        rows.push_back(r);
    }

    const int bit_levels[] = {10, 11, 12, 14, 16};
    struct Variant {
        int bits, speed;
    };
    std::vector<Variant> variants;
    for (int bits : bit_levels) variants.push_back({bits, 5});
    variants.push_back({14, 0});
    variants.push_back({14, 10});
    for (const Variant v : variants) {
        Row r{"Draco sequential point cloud" + std::string(v.speed != 5 ? ", speed " + std::to_string(v.speed) : ""),
              v.bits};
        DracoSettings s;
        s.quantization_bits = v.bits;
        s.speed = v.speed;
        for (uint32_t f = 0; f < frames; ++f) {
            std::vector<uint8_t> enc;
            r.enc_us += time_us([&] { enc = encode_frame(seq.frame(f), n, s); });
            std::vector<float> dec;
            r.dec_us += time_us([&] { dec = decode_positions(enc); });
            r.bytes += double(enc.size());
            for (size_t i = 0; i < floats; ++i)
                r.max_err = std::max(r.max_err, double(std::fabs(dec[i] - seq.frame(f)[i])));
        }
        r.bytes /= frames, r.enc_us /= frames, r.dec_us /= frames, r.max_err /= diag;
        rows.push_back(r);
    }

    if (seq.triangles.empty()) return rows;
    // The probe: decoded vertex j came from source vertex round(x_j).
    std::vector<float> probe(floats, 0.f);
    for (uint32_t i = 0; i < n; ++i) probe[3 * size_t(i)] = float(i);
    DracoSettings ps;
    ps.quantization_bits = 24;
    const DecodedMesh pm = decode_mesh(encode_mesh_edgebreaker(probe.data(), n, seq.triangles, ps));
    std::vector<uint32_t> source_of(pm.positions.size() / 3);
    for (size_t j = 0; j < source_of.size(); ++j) source_of[j] = uint32_t(std::lround(pm.positions[3 * j]));
    if (source_of.size() != n)
        std::fprintf(stderr, "%s: edgebreaker decodes %zu vertices for %u\n", seq.name.c_str(), source_of.size(), n);

    for (int bits : bit_levels) {
        Row r{"Draco edgebreaker mesh", bits};
        DracoSettings s;
        s.quantization_bits = bits;
        for (uint32_t f = 0; f < frames; ++f) {
            std::vector<uint8_t> enc;
            r.enc_us += time_us([&] { enc = encode_mesh_edgebreaker(seq.frame(f), n, seq.triangles, s); });
            DecodedMesh dec;
            r.dec_us += time_us([&] { dec = decode_mesh(enc); });
            r.bytes += double(enc.size());
            if (dec.positions.size() != pm.positions.size()) {
                std::fprintf(stderr, "%s: edgebreaker vertex count differs between frames\n", seq.name.c_str());
                std::exit(1);
            }
            for (size_t j = 0; j < source_of.size(); ++j)
                for (int c = 0; c < 3; ++c)
                    r.max_err = std::max(
                        r.max_err,
                        double(std::fabs(dec.positions[3 * j + c] - seq.frame(f)[3 * size_t(source_of[j]) + c])));
        }
        r.bytes /= frames, r.enc_us /= frames, r.dec_us /= frames, r.max_err /= diag;
        rows.push_back(r);
    }
    {
        std::vector<float> flat(floats, 0.f);
        Row r{"Draco edgebreaker, connectivity only", 14};
        r.has_error = false;
        DracoSettings s;
        r.bytes = double(encode_mesh_edgebreaker(flat.data(), n, seq.triangles, s).size());
        rows.push_back(r);
    }
    measure_delta(seq, rows);
    return rows;
}

// encoding=delta as motexd streams it: one key frame, then deltas, over a played sequence.
void measure_delta(const MeshSequence& seq, std::vector<Row>& rows) {
    constexpr int kPlayed = 2000;
    const uint32_t n = seq.vertex_count;
    const double diag = bounds(seq).diagonal();
    for (double grid_error : {1e-3, 5e-4, 2.5e-4}) {
        BuildParams params;
        params.grid_error = grid_error;
        auto tex = MotionTexture::from_bytes(serialize_mtex(build_texture(seq, params)), seq.name);
        Player player(tex, std::make_shared<MorphCache>(), 1);
        player.set_delta_frames(true);
        GridReconstructor rec(tex->grid(), n);
        double bytes = 0, worst = 0;
        for (int i = 0; i < kPlayed; ++i) {
            const PlayedFrame& f = player.next();
            if (i == 0) {
                rec.key(f.grid_key);
                bytes += double(f.grid_key.size());
            } else {
                rec.delta(f.grid_delta);
                bytes += double(f.grid_delta.size());
            }
            const std::vector<float> p = rec.positions();
            for (uint32_t v = 0; v < n; ++v) {
                const float* a = p.data() + 3 * size_t(v);
                const float* b = f.positions + 3 * size_t(v);
                worst = std::max(worst,
                                 std::sqrt(double(a[0] - b[0]) * (a[0] - b[0]) + double(a[1] - b[1]) * (a[1] - b[1]) +
                                           double(a[2] - b[2]) * (a[2] - b[2])));
            }
        }
        char name[96];
        std::snprintf(name, sizeof name, "motex delta stream, grid error %.2g%s", grid_error,
                      grid_error == BuildParams{}.grid_error ? " (default)" : "");
        Row r{name, 0};
        r.bytes = bytes / kPlayed;
        r.max_err = diag > 0 ? worst / diag : 0;
        if (seq.frame_count > 1) {
            std::vector<int32_t> a(size_t(n) * 3), b(size_t(n) * 3);
            tex->grid().quantize(seq.frame(0), n, a.data());
            tex->grid().quantize(seq.frame(1), n, b.data());
            std::vector<uint8_t> d;
            r.enc_us = time_us([&] { d = encode_grid_delta(a.data(), b.data(), n); });
            GridReconstructor probe(tex->grid(), n);
            probe.key(tex->encoded_key(0));
            r.dec_us = time_us([&] { probe.delta(d); });
        }
        rows.push_back(r);
    }
}

void print(const MeshSequence& seq, const std::vector<Row>& rows) {
    std::printf("\n### %s: %u vertices, %zu faces, %u frames measured\n\n", seq.name.c_str(), seq.vertex_count,
                seq.triangles.size() / 3, seq.frame_count);
    std::printf("| encoding | bits | bytes/frame | bits/vertex | max error / bbox diag | encode us | decode us |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
    for (const Row& r : rows) {
        char bits[8] = "-", err[32] = "-", enc[32] = "-", dec[32] = "-";
        if (r.bits) std::snprintf(bits, sizeof bits, "%d", r.bits);
        if (r.has_error) std::snprintf(err, sizeof err, r.max_err == 0 ? "0" : "%.2e", r.max_err);
        if (r.enc_us > 0) std::snprintf(enc, sizeof enc, "%.0f", r.enc_us);
        if (r.dec_us > 0) std::snprintf(dec, sizeof dec, "%.0f", r.dec_us);
        std::printf("| %s | %s | %.0f | %.2f | %s | %s | %s |\n", r.method.c_str(), bits, r.bytes,
                    r.bytes * 8 / seq.vertex_count, err, enc, dec);
    }
}

// --streams: whole FRAME messages (8-byte header + 28-byte FRAME header + payload) as motexd
// writes them for one stream of 2000 frames (seed 1), per encoding; the basis as GET .../basis
// sends it (stored and exact), and after how many frames basis + weights costs less than draco
// and than delta.
void measure_streams(const MeshSequence& seq) {
    constexpr int kPlayed = 2000;
    const auto t0 = Clock::now();
    auto tex = MotionTexture::from_bytes(serialize_mtex(build_texture(seq, BuildParams{})), seq.name);
    const double build_s = std::chrono::duration<double>(Clock::now() - t0).count();
    Player player(tex, std::make_shared<MorphCache>(), 1);
    player.set_delta_frames(tex->has_grid());
    double draco = 0, delta = 0, weights = 0;
    int terms[5] = {};
    for (int i = 0; i < kPlayed; ++i) {
        const PlayedFrame& f = player.next();
        draco += double(proto::kFramePrefixSize + f.encoded.size());
        delta += double(proto::kFramePrefixSize + (i == 0 ? f.grid_key.size() : f.grid_delta.size()));
        const FrameTerms& t = f.terms;
        weights += double(proto::kFramePrefixSize + proto::weights_payload_size(t));
        ++terms[t.count];
    }
    draco /= kPlayed, delta /= kPlayed, weights /= kPlayed;
    const double stored =
        double(server::BasisBody(
                   "{}", tex->frame_count(), [&](uint32_t f) { return tex->encoded_frame(f); }, nullptr)
                   .size());
    const server::ExactBasis ex = server::encode_exact_basis(*tex);
    const double exact = double(
        server::BasisBody(
            "{}", tex->frame_count(), [&](uint32_t f) { return std::span<const uint8_t>(ex.frames[f]); }, nullptr)
            .size());
    const double v = seq.vertex_count;
    std::printf(
        "| %s | %u x %u | %.0f (%.2f) | %.0f (%.2f) | %.1f (%.3f) | %.0f | %.0f | %.0f / %.0f | %.0f / %.0f | "
        "%d/%d/%d/%d | %.1f |\n",
        seq.name.c_str(), tex->frame_count(), tex->vertex_count(), draco, (draco - 36) * 8 / v, delta,
        (delta - 36) * 8 / v, weights, (weights - 36) * 8 / v, stored, exact, std::ceil(stored / (draco - weights)),
        std::ceil(exact / (draco - weights)), std::ceil(stored / (delta - weights)),
        std::ceil(exact / (delta - weights)), terms[1], terms[2], terms[3], terms[4], build_s);
    std::fflush(stdout);
}

}   // namespace

int main(int argc, char** argv) {
    if (argc > 1 && std::string(argv[1]) == "--streams") {
        fs::path data = argc > 2 ? fs::path(argv[2])
            : std::getenv("MOTEX_SHARED_DATA")
            ? fs::path(std::getenv("MOTEX_SHARED_DATA"))
            : fs::path(__FILE__).parent_path().parent_path() / ".." / "shared" / "data";
        std::printf(
            "| clip | frames x verts | draco B/frame (bits/vertex) | delta B/frame (bits/vertex) | weights B/frame "
            "(bits/vertex) | basis stored B | basis exact B | break-even vs draco, stored / exact basis (frames) | "
            "vs delta, stored / exact | "
            "terms 1/2/3/4 | build s |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---|---:|\n");
        for (const char* name : {"flag", "tree", "collapse", "performer", "drape"}) {
            MeshSequence seq = make_demo(name);
            seq.name = std::string("demo ") + name;
            measure_streams(seq);
        }
        for (const auto& [name, sub] : {std::pair{"horse-gallop", "horse-gallop"}, std::pair{"pdance", "pdance"},
                                        std::pair{"morph-sphere", "morph-sphere/gltf/AnimatedMorphSphere.gltf"},
                                        std::pair{"morph-cube", "morph-cube/gltf/AnimatedMorphCube.gltf"}}) {
            if (!fs::exists(data / sub)) {
                std::printf("| %s | absent (%s) | | | | | | | | | |\n", name, (data / sub).string().c_str());
                continue;
            }
            MeshSequence seq = load_animation((data / sub).string(), LoadOptions{});
            seq.name = name;
            measure_streams(seq);
        }
        return 0;
    }
    fs::path data;
    if (argc > 1)
        data = argv[1];
    else if (const char* env = std::getenv("MOTEX_SHARED_DATA"))
        data = env;
    else
        data = fs::path(__FILE__).parent_path().parent_path() / ".." / "shared" / "data";

    const Zlib zlib;
    if (!zlib.ok()) std::printf("(zlib: libz.so.1 not loadable, rows skipped)\n");

    const MeshSequence synth = synthetic_mesh();
    print(synth, measure(synth, zlib));

    for (const char* name : {"flag", "tree"}) {
        MeshSequence seq = make_demo(name);
        seq.name = std::string("demo ") + name;
        print(seq, measure(seq, zlib));
    }
    // Every animation of ../shared/data: OBJ folders, and the glTF sources of the morph demos.
    const std::pair<const char*, const char*> shared[] = {
        {"horse-gallop", "horse-gallop"},
        {"pdance", "pdance"},
        {"morph-sphere", "morph-sphere/gltf/AnimatedMorphSphere.gltf"},
        {"morph-cube", "morph-cube/gltf/AnimatedMorphCube.gltf"},
    };
    for (const auto& [name, sub] : shared) {
        const fs::path path = data / sub;
        if (!fs::exists(path)) {
            std::printf("\n(%s: %s absent, skipped)\n", name, path.string().c_str());
            continue;
        }
        MeshSequence seq = load_animation(path.string(), LoadOptions{});
        seq.name = name;
        print(seq, measure(seq, zlib));
    }
    return 0;
}
