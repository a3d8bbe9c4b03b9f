#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "core/format/content_hash.h"
#include "core/format/grid_codec.h"
#include "core/format/draco_codec.h"
#include "core/format/error.h"
#include "core/runtime/motion_texture.h"
#include "core/offline/mtex_file.h"
#include "tests/test_support.h"

using namespace motex;
namespace fs = std::filesystem;
namespace L = motex::mtex_layout;

namespace {

// A small but complete texture: 6 frames of a 2x3 grid (6 vertices, 4 faces).
MtexContents sample_contents() {
    MtexContents c;
    c.frame_count = 6;
    c.vertex_count = 6;
    c.fps = 24;
    c.metadata = {{"name", "sample"}, {"fps", 24}, {"params", {{"k", 3}}}, {"stats", {{"transitions", 4}}}};
    c.triangles = {0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4};
    for (uint32_t f = 0; f < c.frame_count; ++f)
        for (uint32_t v = 0; v < c.vertex_count; ++v)
            c.positions.insert(c.positions.end(), {float(v % 3), float(v / 3), 0.1f * std::sin(float(f) + float(v))});
    for (uint32_t i = 0; i < c.frame_count; ++i)
        for (uint32_t j = 0; j < c.frame_count; ++j) c.cost.push_back(float(i > j ? i - j : j - i));
    // Deliberately unsorted; frame 2 has none.
    c.transitions = {
        {5, 0, 1, TransitionKind::Cut, 0, 0.5f, 1.0f},
        {3, 1, 4, TransitionKind::Spline, 0, 1.5f, 0.25f},
        {0, 4, 2, TransitionKind::Blend, 0, 2.5f, 0.75f},
        {3, 0, 3, TransitionKind::Spline, 0, 1.0f, 0.75f},
    };
    c.playable = {1, 1, 0, 1, 1, 1};
    for (uint32_t f = 0; f < c.frame_count; ++f)
        c.encoded_frames.push_back(encode_frame(c.positions.data() + f * 18, c.vertex_count, DracoSettings{}));
    c.encoded_topology = encode_topology(c.positions.data(), c.vertex_count, c.triangles, DracoSettings{});
    return c;
}

struct Entry {
    size_t entry;
    uint64_t offset, size;
};

Entry find_section(const std::vector<uint8_t>& b, uint32_t id) {
    uint32_t count;
    std::memcpy(&count, b.data() + 12, 4);
    for (uint32_t i = 0; i < count; ++i) {
        const size_t e = L::kHeaderSize + i * L::kTableEntrySize;
        uint32_t got;
        std::memcpy(&got, b.data() + e, 4);
        if (got == id) {
            Entry r{e, 0, 0};
            std::memcpy(&r.offset, b.data() + e + 8, 8);
            std::memcpy(&r.size, b.data() + e + 16, 8);
            return r;
        }
    }
    FAIL("no section " << L::fourcc_name(id));
    return {};
}

template <class T>
void poke(std::vector<uint8_t>& b, size_t at, T v) {
    std::memcpy(b.data() + at, &v, sizeof v);
}

// Recomputes the content hash so a deliberate corruption reaches the structural checks.
void rehash(std::vector<uint8_t>& b) {
    const ContentHash h = content_hash(std::span<const uint8_t>(b).subspan(L::kHeaderSize));
    std::memcpy(b.data() + L::kHashOffset, h.bytes.data(), 16);
}

void replace_text(std::vector<uint8_t>& b, const std::string& from, const std::string& to) {
    REQUIRE(from.size() == to.size());
    const Entry m = find_section(b, L::kMeta);
    std::string text(b.begin() + long(m.offset), b.begin() + long(m.offset + m.size));
    const size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    std::memcpy(b.data() + m.offset + at, to.data(), to.size());
}

// Expects an InputError naming "test.mtex" whose message contains `needle`.
void expect_rejected(std::vector<uint8_t> b, const std::string& needle) {
    try {
        (void)MotionTexture::from_bytes(std::move(b), "test.mtex");
        FAIL("accepted a corrupt image; expected: " << needle);
    } catch (const InputError& e) {
        INFO(e.what());
        CHECK(e.file() == "test.mtex");
        CHECK(e.location().rfind("offset ", 0) == 0);
        CHECK(std::string(e.what()).find(needle) != std::string::npos);
    }
}

template <class T>
std::vector<T> vec(std::span<const T> s) {
    return {s.begin(), s.end()};
}

}   // namespace

TEST_CASE("round trip: every accessor returns what was serialized") {
    const MtexContents c = sample_contents();
    const std::vector<uint8_t> bytes = serialize_mtex(c);
    REQUIRE(bytes.size() % 1 == 0);
    const auto tex = MotionTexture::from_bytes(bytes, "mem");

    CHECK(tex->frame_count() == c.frame_count);
    CHECK(tex->vertex_count() == c.vertex_count);
    CHECK(tex->fps() == c.fps);
    CHECK(tex->name() == "sample");
    CHECK(vec(tex->triangles()) == c.triangles);
    CHECK(vec(tex->positions()) == c.positions);
    for (uint32_t f = 0; f < c.frame_count; ++f) {
        CHECK(std::memcmp(tex->frame(f), c.positions.data() + f * 18, 18 * sizeof(float)) == 0);
        CHECK(vec(tex->encoded_frame(f)) == c.encoded_frames[f]);
        CHECK(tex->playable(f) == (c.playable[f] != 0));
    }
    CHECK(vec(tex->encoded_topology()) == c.encoded_topology);
    CHECK(vec(tex->cost_matrix()) == c.cost);

    // Transitions sorted by (from, landing); transitions_from slices them.
    const auto t = tex->transitions();
    REQUIRE(t.size() == 4);
    CHECK((t[0].from == 0 && t[0].landing == 4 && t[0].kind == TransitionKind::Blend && t[0].steps == 2));
    CHECK((t[1].from == 3 && t[1].landing == 0 && t[1].cost == 1.0f));
    CHECK((t[2].from == 3 && t[2].landing == 1 && t[2].weight == 0.25f));
    CHECK((t[3].from == 5 && t[3].landing == 0));
    CHECK(tex->transitions_from(0).size() == 1);
    CHECK(tex->transitions_from(1).empty());
    CHECK(tex->transitions_from(2).empty());
    CHECK(tex->transitions_from(3).size() == 2);
    CHECK(tex->transitions_from(3)[1].landing == 1);
    CHECK(tex->transitions_from(5).size() == 1);
    CHECK_THROWS_AS(tex->transitions_from(6), std::out_of_range);
    CHECK_THROWS_AS(tex->encoded_frame(6), std::out_of_range);

    // Metadata: what the builder gave plus the counts.
    CHECK(tex->metadata()["params"]["k"] == 3);
    CHECK(tex->metadata()["stats"]["transitions"] == 4);
    CHECK(tex->metadata()["frame_count"] == 6);
    CHECK(tex->metadata()["vertex_count"] == 6);

    // Version: the content hash of everything after the header.
    const ContentHash h = content_hash(std::span<const uint8_t>(bytes).subspan(40));
    CHECK(tex->version() == h.hex());
    CHECK(tex->version().size() == 32);
    CHECK(tex->version_id() == h.id());
    CHECK(vec(tex->bytes()) == bytes);
    CHECK(tex->size_bytes() == bytes.size());

    // Decoding what the texture holds gives the frames back.
    const auto decoded = decode_positions(tex->encoded_frame(2));
    REQUIRE(decoded.size() == 18);
    for (size_t i = 0; i < 18; ++i) CHECK(decoded[i] == Approx(c.positions[2 * 18 + i]).margin(1e-3));
}

TEST_CASE("layout: sections are 64-byte aligned and the header is as documented") {
    const auto bytes = serialize_mtex(sample_contents());
    CHECK(std::memcmp(bytes.data(), "MOTEXTEX", 8) == 0);
    uint32_t version, count;
    uint64_t size;
    std::memcpy(&version, bytes.data() + 8, 4);
    std::memcpy(&count, bytes.data() + 12, 4);
    std::memcpy(&size, bytes.data() + 16, 8);
    CHECK(version == kMtexFormatVersion);
    CHECK(count == 10);
    CHECK(size == bytes.size());
    for (uint32_t id :
         {L::kMeta, L::kTris, L::kPos, L::kCost, L::kTrns, L::kTidx, L::kPlay, L::kFofs, L::kFdrc, L::kTdrc})
        CHECK(find_section(bytes, id).offset % 64 == 0);
    CHECK(std::memcmp(bytes.data() + find_section(bytes, L::kMeta).offset, "{", 1) == 0);
}

TEST_CASE("serialization is deterministic and the version follows the content") {
    MtexContents c = sample_contents();
    const auto a = MotionTexture::from_bytes(serialize_mtex(c), "a");
    CHECK(MotionTexture::from_bytes(serialize_mtex(c), "a2")->version() == a->version());

    SECTION("one coordinate") { c.positions[40] += 1e-3f; }
    SECTION("one cost") { c.cost[7] = 9; }
    SECTION("one transition weight") { c.transitions[1].weight = 0.5f; }
    SECTION("playable flag") { c.playable[2] = 1; }
    SECTION("metadata") { c.metadata["params"]["k"] = 4; }
    SECTION("one Draco byte") { c.encoded_frames[3].back() ^= 1; }
    SECTION("topology") { c.encoded_topology.push_back(0); }
    const auto b = MotionTexture::from_bytes(serialize_mtex(c), "b");
    CHECK(b->version() != a->version());
    CHECK(b->version_id() != a->version_id());
}

TEST_CASE("serialize_mtex rejects inconsistent contents") {
    MtexContents c = sample_contents();
    SECTION("positions size") { c.positions.pop_back(); }
    SECTION("cost size") { c.cost.pop_back(); }
    SECTION("playable size") { c.playable.pop_back(); }
    SECTION("encoded frames") { c.encoded_frames.pop_back(); }
    SECTION("triangle index") { c.triangles[4] = 6; }
    SECTION("transition range") { c.transitions[0].landing = 6; }
    SECTION("transition steps") { c.transitions[0].steps = 0; }
    SECTION("metadata name") { c.metadata.erase("name"); }
    SECTION("metadata stats") { c.metadata.erase("stats"); }
    SECTION("no frames") { c = MtexContents{}; }
    CHECK_THROWS_AS(serialize_mtex(c), UsageError);
}

TEST_CASE("open() maps a written file") {
    test::TempDir dir("mtex-open");
    const auto bytes = serialize_mtex(sample_contents());
    const std::string path = (dir / "sample.mtex").string();
    write_file_atomic(path, bytes);
    CHECK(fs::file_size(path) == bytes.size());
    std::shared_ptr<const MotionTexture> tex = MotionTexture::open(path);
    CHECK(tex->version() == MotionTexture::from_bytes(bytes, "mem")->version());
    CHECK(vec(tex->positions()) == sample_contents().positions);

    // Replacing the file (by rename) leaves an open texture intact.
    MtexContents other = sample_contents();
    other.metadata["name"] = "other";
    write_file_atomic(path, serialize_mtex(other));
    CHECK(tex->name() == "sample");
    CHECK(MotionTexture::open(path)->name() == "other");

    SECTION("missing file") { CHECK_THROWS_AS(MotionTexture::open((dir / "nope.mtex").string()), InputError); }
    SECTION("a directory") { CHECK_THROWS_AS(MotionTexture::open(dir.path.string()), InputError); }
    SECTION("an empty file") {
        write_file_atomic((dir / "empty.mtex").string(), {});
        CHECK_THROWS_WITH(MotionTexture::open((dir / "empty.mtex").string()),
                          Catch::Contains("shorter than the 40-byte"));
    }
}

TEST_CASE("header corruption is reported") {
    const auto good = serialize_mtex(sample_contents());

    SECTION("truncated mid-header") {
        for (size_t n : {size_t(0), size_t(7), size_t(20), size_t(39)})
            expect_rejected(std::vector<uint8_t>(good.begin(), good.begin() + long(n)), "shorter than the 40-byte");
    }
    SECTION("truncated after the header") {
        for (size_t n : {size_t(40), size_t(100), good.size() / 2, good.size() - 1}) {
            auto b = std::vector<uint8_t>(good.begin(), good.begin() + long(n));
            expect_rejected(b,
                            "file is truncated: header says " + std::to_string(good.size()) + " bytes, file has " +
                                std::to_string(n));
        }
    }
    SECTION("trailing bytes") {
        auto b = good;
        b.push_back(0);
        expect_rejected(b, "trailing bytes");
    }
    SECTION("wrong magic") {
        auto b = good;
        b[3] = 'Z';
        expect_rejected(b, "bad magic");
    }
    SECTION("future version") {
        auto b = good;
        poke<uint32_t>(b, 8, 2);
        expect_rejected(b, "unsupported .mtex format version 2 (this build reads version 1)");
    }
    SECTION("hash field") {
        auto b = good;
        b[30] ^= 1;
        expect_rejected(b, "content hash mismatch: file is corrupted");
    }
}

TEST_CASE("a flipped byte anywhere after the header fails the content hash") {
    const auto good = serialize_mtex(sample_contents());
    // The table, then a byte in each section.
    auto b = good;
    b[L::kHeaderSize + 5] ^= 0x40;
    expect_rejected(b, "content hash mismatch");
    for (uint32_t id :
         {L::kMeta, L::kTris, L::kPos, L::kCost, L::kTrns, L::kTidx, L::kPlay, L::kFofs, L::kFdrc, L::kTdrc}) {
        const Entry e = find_section(good, id);
        INFO("section " << L::fourcc_name(id));
        REQUIRE(e.size > 0);
        b = good;
        b[e.offset + e.size / 2] ^= 0x01;
        expect_rejected(b, "content hash mismatch: file is corrupted");
    }
}

TEST_CASE("structural corruption (hash recomputed) is reported") {
    const auto good = serialize_mtex(sample_contents());
    auto b = good;
    std::string needle;
    const Entry tris = find_section(good, L::kTris), pos = find_section(good, L::kPos),
                trns = find_section(good, L::kTrns), tidx = find_section(good, L::kTidx),
                fofs = find_section(good, L::kFofs), play = find_section(good, L::kPlay),
                tdrc = find_section(good, L::kTdrc), meta = find_section(good, L::kMeta);

    SECTION("section table too long") {
        poke<uint32_t>(b, 12, 1000000);
        needle = "section table of 1000000 entries";
    }
    SECTION("missing section") {
        poke<uint32_t>(b, tdrc.entry, L::fourcc("XXXX"));
        needle = "missing section TDRC";
    }
    SECTION("duplicate section") {
        poke<uint32_t>(b, tdrc.entry, L::kTris);
        needle = "duplicate section TRIS";
    }
    SECTION("misaligned section") {
        poke<uint64_t>(b, pos.entry + 8, pos.offset + 4);
        needle = "not 64-byte aligned";
    }
    SECTION("section past the end") {
        poke<uint64_t>(b, tdrc.entry + 16, good.size());
        needle = "runs past the end";
    }
    SECTION("section over the table") {
        poke<uint64_t>(b, meta.entry + 8, 0);
        needle = "overlaps the header";
    }
    SECTION("overlapping sections") {
        poke<uint64_t>(b, tris.entry + 16, pos.offset - tris.offset + 12);
        needle = "overlaps section";
    }
    SECTION("section size inconsistent with counts") {
        replace_text(b, "\"frame_count\":6", "\"frame_count\":7");
        needle = "section POS is";
    }
    SECTION("TRIS size") {
        poke<uint64_t>(b, tris.entry + 16, tris.size - 4);
        needle = "not a multiple of 12";
    }
    SECTION("POS size") {
        poke<uint64_t>(b, pos.entry + 16, pos.size - 12);
        needle = "section POS is";
    }
    SECTION("triangle index out of range") {
        poke<uint32_t>(b, tris.offset + 16, 6);
        needle = "triangle 1 uses vertex 6 of 6";
    }
    SECTION("NaN in positions") {
        poke<float>(b, pos.offset + 4 * 20, std::numeric_limits<float>::quiet_NaN());
        needle = "in frame 1 is not a finite number";
    }
    SECTION("infinity in positions") {
        poke<float>(b, pos.offset, INFINITY);
        needle = "in frame 0 is not a finite number";
    }
    SECTION("transition from out of range") {
        poke<uint32_t>(b, trns.offset + 60, 6);
        needle = "transition 3: from frame 6 out of range";
    }
    SECTION("transition landing out of range") {
        poke<uint32_t>(b, trns.offset + 4, 99);
        needle = "transition 0: landing frame 99 out of range";
    }
    SECTION("transition steps 0") {
        poke<uint16_t>(b, trns.offset + 28, 0);
        needle = "transition 1: steps is 0";
    }
    SECTION("transition kind unknown") {
        poke<uint8_t>(b, trns.offset + 10, 7);
        needle = "transition 0: unknown kind 7";
    }
    // Records the structure allows but playback cannot synthesize (issue 10: SEGV in synthesize).
    SECTION("blend window before frame 0") {
        poke<uint32_t>(b, trns.offset + 4, 0);
        needle = "transition 0 (0 -> 0, 2 steps, blend): the blend's landing is fewer than steps - 1";
    }
    SECTION("retrace landing after from") {
        poke<uint8_t>(b, trns.offset + 10, uint8_t(TransitionKind::Retrace));
        needle = "transition 0 (0 -> 4, 2 steps, retrace): a retrace needs a landing before its from frame";
    }
    SECTION("retrace without turns") {   // 3 -> 0 in 3 steps: no steps left to turn in
        poke<uint8_t>(b, trns.offset + 20 + 10, uint8_t(TransitionKind::Retrace));
        needle = "transition 1 (3 -> 0, 3 steps, retrace): a retrace's steps - (from - landing) must be even";
    }
    SECTION("retrace with an odd turn count") {   // 5 -> 0 in 6 steps: 1 step for two turns
        poke<uint16_t>(b, trns.offset + 60 + 8, 6);
        poke<uint8_t>(b, trns.offset + 60 + 10, uint8_t(TransitionKind::Retrace));
        needle = "transition 3 (5 -> 0, 6 steps, retrace): a retrace's steps - (from - landing) must be even";
    }
    SECTION("65535 steps") {
        poke<uint16_t>(b, trns.offset + 8, 65535);
        needle = "steps the texture's playback.max_steps allows";
    }
    SECTION("transitions out of order") {
        poke<uint32_t>(b, trns.offset + 20 + 4, 2);
        needle = "out of order";
    }
    SECTION("TIDX not monotonic") {
        poke<uint32_t>(b, tidx.offset + 8, 0);
        needle = "TIDX is not monotonic at frame 2";
    }
    SECTION("TIDX points at the wrong frame") {
        poke<uint32_t>(b, tidx.offset + 4, 0);
        needle = "TIDX range of frame 1";
    }
    SECTION("TIDX past the end") {
        poke<uint32_t>(b, tidx.offset + 24, 5);
        needle = "TIDX points past";
    }
    SECTION("FOFS not monotonic") {
        poke<uint64_t>(b, fofs.offset + 16, 0);
        needle = "FOFS is not monotonic at frame 2";
    }
    SECTION("FOFS past FDRC end") {
        poke<uint64_t>(b, fofs.offset + 48, 1u << 20);
        needle = "FOFS ends at 1048576 but FDRC is";
    }
    SECTION("PLAY value") {
        poke<uint8_t>(b, play.offset + 1, 2);
        needle = "PLAY value 2";
    }
    SECTION("META not JSON") {
        b[meta.offset + 1] = '#';
        needle = "META is not valid JSON";
    }
    SECTION("META missing name") {
        replace_text(b, "\"name\"", "\"nAme\"");
        needle = "META lacks \"name\"";
    }
    SECTION("META missing params") {
        replace_text(b, "\"params\"", "\"paramz\"");
        needle = "META lacks \"params\"";
    }
    SECTION("META missing stats") {
        replace_text(b, "\"stats\"", "\"statz\"");
        needle = "META lacks \"stats\"";
    }
    SECTION("META missing vertex_count") {
        replace_text(b, "\"vertex_count\"", "\"vertex_kount\"");
        needle = "META lacks \"vertex_count\"";
    }
    SECTION("META bad count") {
        replace_text(b, "\"vertex_count\":6", "\"vertex_count\":0");
        needle = "must be a positive 32-bit integer";
    }
    SECTION("META bad fps") {
        replace_text(b, "\"fps\":24.0", "\"fps\":-4.0");
        needle = "\"fps\" must be a positive number";
    }
    rehash(b);
    expect_rejected(b, needle);
}

TEST_CASE("a well-formed retrace record reads and plays its terms") {
    auto b = serialize_mtex(sample_contents());
    const Entry trns = find_section(b, L::kTrns);
    poke<uint16_t>(b, trns.offset + 60 + 8, 9);   // 5 -> 0: 5 frames back, turns of 2 steps
    poke<uint8_t>(b, trns.offset + 60 + 10, uint8_t(TransitionKind::Retrace));
    rehash(b);
    const auto tex = MotionTexture::from_bytes(b, "x.mtex");
    const Transition& t = tex->transitions()[3];
    REQUIRE(t.kind == TransitionKind::Retrace);
    CHECK(t.turn_steps() == 2u);
}

TEST_CASE("error messages name the file and the offset") {
    auto b = serialize_mtex(sample_contents());
    const Entry tris = find_section(b, L::kTris);
    poke<uint32_t>(b, tris.offset + 8, 100);
    rehash(b);
    try {
        (void)MotionTexture::from_bytes(b, "x.mtex");
        FAIL("accepted");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()) ==
              "x.mtex:offset " + std::to_string(tris.offset + 8) + ": triangle 0 uses vertex 100 of 6");
    }
}

TEST_CASE("write_file_atomic") {
    test::TempDir dir("mtex-atomic");
    const std::vector<uint8_t> data = {1, 2, 3, 4, 5};
    const std::string path = (dir / "f.bin").string();
    const auto entries = [&] {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(dir.path)) names.push_back(e.path().filename().string());
        return names;
    };

    write_file_atomic(path, data);
    CHECK(test::read_text(path) == std::string("\x01\x02\x03\x04\x05"));
    CHECK(entries() == std::vector<std::string>{"f.bin"});
    CHECK((fs::status(path).permissions() & fs::perms::others_read) != fs::perms::none);

    // Overwrite: replaced whole, still no leftovers.
    write_file_atomic(path, std::vector<uint8_t>{9});
    CHECK(test::read_text(path) == std::string("\x09"));
    CHECK(entries() == std::vector<std::string>{"f.bin"});

    // A failing write throws and leaves nothing behind.
    CHECK_THROWS_AS(write_file_atomic((dir / "no-such-dir" / "f.bin").string(), data), std::runtime_error);
    // Rename onto a directory fails after the temp file exists: it must be cleaned up.
    fs::create_directories(dir / "taken" / "sub");
    CHECK_THROWS_AS(write_file_atomic((dir / "taken").string(), data), std::runtime_error);
    auto names = entries();
    std::sort(names.begin(), names.end());
    CHECK(names == std::vector<std::string>{"f.bin", "taken"});
}

namespace {

// sample_contents() with delta frames on a grid of step 0.01.
MtexContents sample_with_grid() {
    MtexContents c = sample_contents();
    Grid g;
    g.step = 0.01;
    c.metadata["grid"] = g.to_json();
    std::vector<int32_t> q(c.positions.size());
    for (uint32_t f = 0; f < c.frame_count; ++f) g.quantize(c.positions.data() + f * 18, 6, q.data() + f * 18);
    for (uint32_t f = 0; f < c.frame_count; ++f) {
        c.grid_keys.push_back(encode_grid_frame(q.data() + f * 18, 6));
        c.grid_steps.push_back(f + 1 < c.frame_count ? encode_grid_delta(q.data() + f * 18, q.data() + (f + 1) * 18, 6)
                                                     : std::vector<uint8_t>{});
    }
    return c;
}

}   // namespace

TEST_CASE("delta sections: round trip, and corruption is reported") {
    const MtexContents c = sample_with_grid();
    const auto good = serialize_mtex(c);
    const auto tex = MotionTexture::from_bytes(good, "mem");
    REQUIRE(tex->has_grid());
    CHECK(tex->grid().step == 0.01);
    for (uint32_t f = 0; f < c.frame_count; ++f) {
        CHECK(vec(tex->encoded_key(f)) == c.grid_keys[f]);
        CHECK(vec(tex->encoded_step(f)) == c.grid_steps[f]);
    }
    CHECK_FALSE(MotionTexture::from_bytes(serialize_mtex(sample_contents()), "mem")->has_grid());

    MtexContents bad = c;
    bad.metadata.erase("grid");
    CHECK_THROWS_AS(serialize_mtex(bad), UsageError);
    bad = c;
    bad.grid_steps.pop_back();
    CHECK_THROWS_AS(serialize_mtex(bad), UsageError);

    auto b = good;
    std::string needle;
    const Entry gkof = find_section(good, L::kGkof), gdof = find_section(good, L::kGdof);
    SECTION("a missing delta section") {
        poke<uint32_t>(b, gdof.entry, L::fourcc("XDOF"));
        needle = "found 3 of the sections";
    }
    SECTION("grid metadata missing") {
        replace_text(b, "\"grid\"", "\"grix\"");
        needle = "and no grid";
    }
    SECTION("bad grid step") {
        replace_text(b, "\"step\":0.01", "\"step\":-0.1");
        needle = "META \"grid\"";
    }
    SECTION("GKOF size") {
        poke<uint64_t>(b, gkof.entry + 16, gkof.size - 8);
        needle = "section GKOF is";
    }
    SECTION("GDOF not monotonic") {
        poke<uint64_t>(b, gdof.offset + 16, 0);
        needle = "GDOF is not monotonic at frame 2";
    }
    SECTION("GKOF end") {
        poke<uint64_t>(b, gkof.offset + 48, 1u << 20);
        needle = "GKOF does not end";
    }
    SECTION("an empty key frame") {
        poke<uint64_t>(b, gkof.offset + 8, 0);
        needle = "no key frame for frame 0";
    }
    rehash(b);
    expect_rejected(b, needle);
}
