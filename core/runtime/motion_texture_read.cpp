// The validating reader of a .mtex image (core/format/mtex_layout.h): what MotionTexture's
// constructor runs. Every check names the source and the absolute byte offset it failed at;
// the stages run in the file's order of dependence (header and hash, section table, META's
// counts, the sections sized by them, records, delta frames, surface), so a file with several
// faults reports the first in that order.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "core/format/content_hash.h"
#include "core/format/error.h"
#include "core/format/mtex_layout.h"
#include "core/format/node_transform.h"
#include "core/format/surface.h"
#include "core/format/value_limits.h"
#include "core/runtime/morph.h"
#include "core/runtime/motion_texture.h"
#include "core/runtime/playback_params.h"

namespace motex {

namespace {

using namespace mtex_layout;
using u128 = unsigned __int128;   // section-size arithmetic on untrusted counts must not wrap

template <class T>
T load(const uint8_t* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

struct SectionRef {
    uint64_t offset = 0, size = 0;
    size_t entry = 0;   // table entry offset, for messages
};

// Validation context: every failure names the source and an absolute byte offset.
struct Checker {
    const std::string& source;
    std::span<const uint8_t> bytes;

    [[noreturn]] void fail(uint64_t offset, const std::string& msg) const {
        throw InputError(source, InputError::at_offset(offset), msg);
    }
    template <class T>
    std::span<const T> view(const SectionRef& s) const {
        return {reinterpret_cast<const T*>(bytes.data() + s.offset), size_t(s.size / sizeof(T))};
    }
    void expect_size(const SectionRef& s, const char* name, u128 expected, const char* what) const {
        if (u128(s.size) != expected)
            fail(s.entry + 16,
                 std::string("section ") + name + " is " + std::to_string(s.size) + " bytes, expected " +
                     std::to_string(uint64_t(expected)) + " (" + what + ")");
    }
};

}   // namespace

// An image being read: its bytes and source (for errors), and its section table once read.
struct MotionTexture::Image : Checker {
    const uint8_t* base = nullptr;
    uint64_t file_size = 0;
    std::map<uint32_t, SectionRef> found{};
    const SectionRef *meta = nullptr, *tris = nullptr, *pos = nullptr, *cost = nullptr, *trns = nullptr,
                     *tidx = nullptr, *play = nullptr, *fofs = nullptr, *fdrc = nullptr, *tdrc = nullptr;

    const SectionRef* optional_section(uint32_t id) const {
        auto it = found.find(id);
        return it == found.end() ? nullptr : &it->second;
    }
    const SectionRef& section(uint32_t id) const {
        auto it = found.find(id);
        if (it == found.end()) fail(12, "missing section " + fourcc_name(id));
        return it->second;
    }
};

void MotionTexture::read(const std::string& source) {
    Image img{{source, bytes_}, bytes_.data(), bytes_.size()};
    const Checker& ck = img;
    const uint8_t* base = img.base;
    const uint64_t file_size = img.file_size;

    // Header.
    if (file_size < kHeaderSize)
        ck.fail(file_size,
                "file is " + std::to_string(file_size) + " bytes, shorter than the " + std::to_string(kHeaderSize) +
                    "-byte .mtex header");
    if (std::memcmp(base, kMagic, sizeof kMagic) != 0) ck.fail(0, "bad magic: not a .mtex file");
    const uint32_t format = load<uint32_t>(base + 8);
    if (format != kMtexFormatVersion)
        ck.fail(8,
                "unsupported .mtex format version " + std::to_string(format) + " (this build reads version " +
                    std::to_string(kMtexFormatVersion) + ")");
    const uint64_t declared = load<uint64_t>(base + 16);
    if (declared != file_size)
        ck.fail(16,
                std::string(declared > file_size ? "file is truncated" : "file has trailing bytes") + ": header says " +
                    std::to_string(declared) + " bytes, file has " + std::to_string(file_size));
    if (reinterpret_cast<uintptr_t>(base) % 8 != 0)   // mmap is page-aligned, vectors 16-aligned
        ck.fail(0, "image is not 8-byte aligned in memory");
    ContentHash stored;
    std::memcpy(stored.bytes.data(), base + kHashOffset, stored.bytes.size());
    if (content_hash(bytes_.subspan(kHeaderSize)) != stored)
        ck.fail(kHashOffset, "content hash mismatch: file is corrupted");
    version_ = stored.hex();
    version_id_ = stored.id();

    // Section table. The hash passed, so what follows catches writer bugs and hand-made files.
    const uint32_t count = load<uint32_t>(base + 12);
    const uint64_t table_end = kHeaderSize + uint64_t(count) * kTableEntrySize;
    if (table_end > file_size)
        ck.fail(12, "section table of " + std::to_string(count) + " entries runs past the end of the file");
    std::vector<std::pair<uint64_t, uint64_t>> extents;   // (offset, table entry)
    for (uint32_t i = 0; i < count; ++i) {
        const size_t e = kHeaderSize + size_t(i) * kTableEntrySize;
        const uint32_t id = load<uint32_t>(base + e);
        const SectionRef s{load<uint64_t>(base + e + 8), load<uint64_t>(base + e + 16), e};
        const std::string name = fourcc_name(id);
        if (s.offset % kAlign != 0)
            ck.fail(e + 8, "section " + name + " offset " + std::to_string(s.offset) + " is not 64-byte aligned");
        if (s.offset < table_end) ck.fail(e + 8, "section " + name + " overlaps the header or section table");
        if (s.size > file_size || s.offset > file_size - s.size)
            ck.fail(e + 16,
                    "section " + name + " (offset " + std::to_string(s.offset) + ", " + std::to_string(s.size) +
                        " bytes) runs past the end of the file");
        if (!img.found.emplace(id, s).second) ck.fail(e, "duplicate section " + name);
        extents.emplace_back(s.offset, e);
    }
    std::sort(extents.begin(), extents.end());
    for (size_t i = 1; i < extents.size(); ++i) {
        const uint64_t prev_end = extents[i - 1].first + load<uint64_t>(base + extents[i - 1].second + 16);
        if (extents[i].first < prev_end)
            ck.fail(extents[i].second + 8,
                    "section " + fourcc_name(load<uint32_t>(base + extents[i].second)) + " overlaps section " +
                        fourcc_name(load<uint32_t>(base + extents[i - 1].second)));
    }
    img.meta = &img.section(kMeta);
    img.tris = &img.section(kTris);
    img.pos = &img.section(kPos);
    img.cost = &img.section(kCost);
    img.trns = &img.section(kTrns);
    img.tidx = &img.section(kTidx);
    img.play = &img.section(kPlay);
    img.fofs = &img.section(kFofs);
    img.fdrc = &img.section(kFdrc);
    img.tdrc = &img.section(kTdrc);

    read_meta(img);
    read_frames(img);
    read_transitions(img);
    read_frame_offsets(img);
    read_delta_frames(img);
    read_surface(img);
}

// META: the counts every other section is checked against.
void MotionTexture::read_meta(const Image& ck) {
    const SectionRef& meta = *ck.meta;
    const uint8_t* base = ck.base;
    const char* meta_text = reinterpret_cast<const char*>(base + meta.offset);
    try {
        metadata_ = nlohmann::json::parse(meta_text, meta_text + meta.size);
    } catch (const nlohmann::json::parse_error& e) {
        ck.fail(meta.offset + (e.byte > 0 ? e.byte - 1 : 0), "META is not valid JSON");
    } catch (const nlohmann::json::exception& e) {   // e.g. a number past a double's range
        ck.fail(meta.offset, std::string("META is not valid JSON: ") + e.what());
    }
    if (!metadata_.is_object()) ck.fail(meta.offset, "META is not a JSON object");
    const auto field = [&](const char* key) -> const nlohmann::json& {
        auto it = metadata_.find(key);
        if (it == metadata_.end()) ck.fail(meta.offset, std::string("META lacks \"") + key + "\"");
        return *it;
    };
    const auto count_field = [&](const char* key) -> uint32_t {
        const auto& v = field(key);
        if (!v.is_number_unsigned() || v.get<uint64_t>() == 0 || v.get<uint64_t>() > UINT32_MAX)
            ck.fail(meta.offset, std::string("META \"") + key + "\" must be a positive 32-bit integer");
        return v.get<uint32_t>();
    };
    if (!field("name").is_string()) ck.fail(meta.offset, "META \"name\" must be a string");
    name_ = field("name").get<std::string>();
    const auto& fps = field("fps");
    if (!fps.is_number() || !std::isfinite(fps.get<double>()) || fps.get<double>() <= 0)
        ck.fail(meta.offset, "META \"fps\" must be a positive number");
    if (fps.get<double>() > kMaxTextureFps)
        ck.fail(meta.offset, "META \"fps\" is above " + std::to_string(int(kMaxTextureFps)));
    fps_ = fps.get<float>();
    // Fields that drive work at playback: limits of on-demand planning, Draco settings.
    if (const std::string e = playback_error(metadata_); !e.empty()) ck.fail(meta.offset, "META " + e);
    if (auto d = metadata_.find("draco"); d != metadata_.end()) {
        const auto small_int = [&](const char* key, int lo, int hi) {
            auto v = d->find(key);
            if (v != d->end() && (!v->is_number_integer() || v->get<int64_t>() < lo || v->get<int64_t>() > hi))
                ck.fail(meta.offset,
                        std::string("META \"draco.") + key + "\" must be an integer in [" + std::to_string(lo) + ", " +
                            std::to_string(hi) + "]");
        };
        if (!d->is_object()) ck.fail(meta.offset, "META \"draco\" must be an object");
        small_int(
            "quantization_bits", 8,
            24);   // the builder's range (motex build --quantization): more bits make Draco's entropy tables 2^bits long
        small_int("speed", 0, 10);
    }
    (void)field("params");
    (void)field("stats");
    frame_count_ = count_field("frame_count");
    vertex_count_ = count_field("vertex_count");
    // The builder's minimum: playback reads a frame's neighbours (spline tangents, the on-demand
    // morph out of a dead end), so a one-frame image would read past its data.
    if (frame_count_ < 2)
        ck.fail(meta.offset,
                "META \"frame_count\" is " + std::to_string(frame_count_) + ": a texture needs at least 2 frames");
}

// The sections META's counts size, their views, and the records that index vertices or frames.
void MotionTexture::read_frames(const Image& ck) {
    const SectionRef &tris = *ck.tris, &pos = *ck.pos, &cost = *ck.cost, &trns = *ck.trns, &tidx = *ck.tidx,
                     &play = *ck.play, &fofs = *ck.fofs, &fdrc = *ck.fdrc, &tdrc = *ck.tdrc;
    const u128 F = frame_count_, V = vertex_count_;
    if (tris.size % 12 != 0)
        ck.fail(tris.entry + 16, "section TRIS size " + std::to_string(tris.size) + " is not a multiple of 12");
    ck.expect_size(pos, "POS", F * V * 12, "frame_count * vertex_count * 3 floats");
    ck.expect_size(cost, "COST", F * F * 4, "frame_count^2 floats");
    if (trns.size % sizeof(Transition) != 0)
        ck.fail(trns.entry + 16, "section TRNS size " + std::to_string(trns.size) + " is not a multiple of 20");
    ck.expect_size(tidx, "TIDX", (F + 1) * 4, "frame_count + 1 u32");
    ck.expect_size(play, "PLAY", F, "frame_count bytes");
    ck.expect_size(fofs, "FOFS", (F + 1) * 8, "frame_count + 1 u64");

    triangles_ = ck.view<uint32_t>(tris);
    positions_ = ck.view<float>(pos);
    cost_ = ck.view<float>(cost);
    transitions_ = ck.view<Transition>(trns);
    transition_index_ = ck.view<uint32_t>(tidx);
    playable_ = ck.view<uint8_t>(play);
    frame_offsets_ = ck.view<uint64_t>(fofs);
    encoded_frames_ = ck.view<uint8_t>(fdrc);
    encoded_topology_ = ck.view<uint8_t>(tdrc);

    // Records.
    for (size_t i = 0; i < triangles_.size(); ++i)
        if (triangles_[i] >= vertex_count_)
            ck.fail(tris.offset + 4 * i,
                    "triangle " + std::to_string(i / 3) + " uses vertex " + std::to_string(triangles_[i]) + " of " +
                        std::to_string(vertex_count_));
    // The loaders' bound (core/io/load_limits.h): splines of larger coordinates overflow Draco's
    // integer quantization (a crash in its entropy coder, found by fuzz/fuzz_mtex_open).
    for (size_t i = 0; i < positions_.size(); ++i)
        if (!std::isfinite(positions_[i]) || std::fabs(positions_[i]) > kMaxCoordinate)
            ck.fail(pos.offset + 4 * i,
                    "coordinate " + std::to_string(positions_[i]) + " in frame " +
                        std::to_string(i / (size_t(vertex_count_) * 3)) + " is not a finite number within +-1e15");
    for (size_t i = 0; i < playable_.size(); ++i)
        if (playable_[i] > 1) ck.fail(play.offset + i, "PLAY value " + std::to_string(playable_[i]) + " is not 0 or 1");
}

// TRNS and its per-frame index TIDX: every transition playable on this texture.
void MotionTexture::read_transitions(const Image& ck) {
    const SectionRef &trns = *ck.trns, &tidx = *ck.tidx;
    const uint16_t max_steps = max_record_steps(playback_params(metadata_).limits.max_steps, frame_count_);
    for (size_t i = 0; i < transitions_.size(); ++i) {
        const Transition& t = transitions_[i];
        const uint64_t at = trns.offset + i * sizeof(Transition);
        const std::string which = "transition " + std::to_string(i);
        if (t.from >= frame_count_) ck.fail(at, which + ": from frame " + std::to_string(t.from) + " out of range");
        if (t.landing >= frame_count_)
            ck.fail(at + 4, which + ": landing frame " + std::to_string(t.landing) + " out of range");
        if (t.steps == 0) ck.fail(at + 8, which + ": steps is 0");
        if (uint8_t(t.kind) > uint8_t(kLastTransitionKind))
            ck.fail(at + 10, which + ": unknown kind " + std::to_string(unsigned(t.kind)));
        // Playback synthesizes these frames: they must exist for this texture (see feasible).
        if (const std::string why = transition_problem(t, frame_count_, max_steps); !why.empty())
            ck.fail(at + 8,
                    which + " (" + std::to_string(t.from) + " -> " + std::to_string(t.landing) + ", " +
                        std::to_string(t.steps) + " steps, " + to_string(t.kind) + "): " + why);
        if (!std::isfinite(t.weight) || t.weight < 0) ck.fail(at + 16, which + ": weight must be a finite number >= 0");
        if (i > 0) {
            const Transition& p = transitions_[i - 1];
            if (t.from < p.from || (t.from == p.from && t.landing < p.landing))
                ck.fail(at, which + " is out of order (records must be sorted by from, landing)");
        }
    }
    if (transition_index_[0] != 0) ck.fail(tidx.offset, "TIDX does not start at 0");
    for (size_t f = 0; f < frame_count_; ++f) {
        const uint32_t lo = transition_index_[f], hi = transition_index_[f + 1];
        if (hi < lo) ck.fail(tidx.offset + 4 * (f + 1), "TIDX is not monotonic at frame " + std::to_string(f + 1));
        if (hi > transitions_.size()) ck.fail(tidx.offset + 4 * (f + 1), "TIDX points past the last transition");
        for (uint32_t i = lo; i < hi; ++i)
            if (transitions_[i].from != f)
                ck.fail(tidx.offset + 4 * f,
                        "TIDX range of frame " + std::to_string(f) + " holds transition " + std::to_string(i) +
                            " from frame " + std::to_string(transitions_[i].from));
    }
    if (transition_index_[frame_count_] != transitions_.size())
        ck.fail(tidx.offset + 4 * uint64_t(frame_count_), "TIDX does not end at the transition count");
}

// FOFS: frame f's Draco bytes are FDRC[FOFS[f], FOFS[f + 1]).
void MotionTexture::read_frame_offsets(const Image& ck) {
    const SectionRef &fofs = *ck.fofs, &fdrc = *ck.fdrc;
    if (frame_offsets_[0] != 0) ck.fail(fofs.offset, "FOFS does not start at 0");
    for (size_t f = 0; f < frame_count_; ++f)
        if (frame_offsets_[f + 1] < frame_offsets_[f])
            ck.fail(fofs.offset + 8 * (f + 1), "FOFS is not monotonic at frame " + std::to_string(f + 1));
    if (frame_offsets_[frame_count_] != fdrc.size)
        ck.fail(fofs.offset + 8 * uint64_t(frame_count_),
                "FOFS ends at " + std::to_string(frame_offsets_[frame_count_]) + " but FDRC is " +
                    std::to_string(fdrc.size) + " bytes");
}

void MotionTexture::read_delta_frames(const Image& ck) {
    const SectionRef& meta = *ck.meta;
    const u128 F = frame_count_;
    // Delta frames: all four sections and META "grid", or none of them.
    const SectionRef *gkof = ck.optional_section(kGkof), *gkey = ck.optional_section(kGkey),
                     *gdof = ck.optional_section(kGdof), *gdlt = ck.optional_section(kGdlt);
    const int grid_sections = (gkof != nullptr) + (gkey != nullptr) + (gdof != nullptr) + (gdlt != nullptr);
    const bool grid_meta = metadata_.contains("grid");
    if (grid_sections != 0 && (grid_sections != 4 || !grid_meta))
        ck.fail(12,
                "delta frames need sections GKOF, GKEY, GDOF, GDLT and META \"grid\"; found " +
                    std::to_string(grid_sections) + " of the sections" + (grid_meta ? "" : " and no grid"));
    if (grid_sections == 4) {
        try {
            grid_ = Grid::from_json(metadata_["grid"]);
        } catch (const std::exception& e) {
            ck.fail(meta.offset, std::string("META \"grid\": ") + e.what());
        }
        const auto offsets = [&](const SectionRef& ofs, const SectionRef& data, const char* oname, const char* dname) {
            ck.expect_size(ofs, oname, (F + 1) * 8, "frame_count + 1 u64");
            auto o = ck.view<uint64_t>(ofs);
            if (o[0] != 0) ck.fail(ofs.offset, std::string(oname) + " does not start at 0");
            for (size_t f = 0; f < frame_count_; ++f)
                if (o[f + 1] < o[f])
                    ck.fail(ofs.offset + 8 * (f + 1),
                            std::string(oname) + " is not monotonic at frame " + std::to_string(f + 1));
            if (o[frame_count_] != data.size)
                ck.fail(ofs.offset + 8 * uint64_t(frame_count_),
                        std::string(oname) + " does not end at the size of " + dname);
            return o;
        };
        key_offsets_ = offsets(*gkof, *gkey, "GKOF", "GKEY");
        step_offsets_ = offsets(*gdof, *gdlt, "GDOF", "GDLT");
        keys_ = ck.view<uint8_t>(*gkey);
        steps_ = ck.view<uint8_t>(*gdlt);
        for (size_t f = 0; f < frame_count_; ++f)
            if (key_offsets_[f + 1] == key_offsets_[f])
                ck.fail(gkof->offset + 8 * f, "GKEY holds no key frame for frame " + std::to_string(f));
    }
}

void MotionTexture::read_surface(const Image& ck) {
    const uint8_t* base = ck.base;
    const u128 V = vertex_count_;
    // The surface of a glTF source: as hostile as the rest, it ends up in every GLB export.
    if (const SectionRef* uv = ck.optional_section(kUv0)) {
        ck.expect_size(*uv, "UV0", V * 8, "vertex_count * 2 floats");
        uv0_ = ck.view<float>(*uv);
        if (const std::string e = texcoord_problem(uv0_); !e.empty()) ck.fail(uv->offset, "UV0: " + e);
    }
    const SectionRef *matl = ck.optional_section(kMatl), *mimg = ck.optional_section(kMimg);
    if (mimg && !matl) ck.fail(mimg->entry, "section MIMG without MATL");
    if (matl) {
        try {
            material_ = parse_material_json({reinterpret_cast<const char*>(base + matl->offset), size_t(matl->size)});
        } catch (const std::runtime_error& e) {
            ck.fail(matl->offset, e.what());
        }
        // MIMG split by the images' byteLength, in order; material_problem checks the rest.
        const std::span<const uint8_t> all = mimg ? ck.view<uint8_t>(*mimg) : std::span<const uint8_t>{};
        uint64_t at = 0;
        if (auto imgs = material_.is_object() ? material_.find("images") : material_.end();
            material_.is_object() && imgs != material_.end() && imgs->is_array() && imgs->size() <= kMaxMaterialImages)
            for (const auto& img : *imgs) {
                const auto n = img.is_object() ? img.find("byteLength") : img.end();
                if (!img.is_object() || n == img.end() || !n->is_number_unsigned()) break;
                if (n->get<uint64_t>() > all.size() - at)
                    ck.fail(mimg ? mimg->entry + 16 : matl->offset,
                            "MATL's images need more bytes than section MIMG's " + std::to_string(all.size()));
                material_images_.push_back(all.subspan(size_t(at), size_t(n->get<uint64_t>())));
                at += n->get<uint64_t>();
            }
        if (const std::string e = material_problem(material_, material_images_); !e.empty())
            ck.fail(matl->offset, "MATL: " + e);
        if (at != all.size())
            ck.fail(mimg->entry + 16, "section MIMG has " + std::to_string(all.size() - at) + " bytes no image uses");
    }
    if (const SectionRef* x = ck.optional_section(kXfrm)) {   // exports apply its inverse
        ck.expect_size(*x, "XFRM", 128, "16 doubles");
        node_transform_ = ck.view<double>(*x);
        if (const std::string e = node_matrix_problem(node_transform_); !e.empty())
            ck.fail(x->offset, "XFRM: matrix " + e);
    }
}

}   // namespace motex
