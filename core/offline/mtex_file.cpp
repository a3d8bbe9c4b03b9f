#include "core/offline/mtex_file.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

#include "core/format/content_hash.h"
#include "core/format/error.h"

namespace motex {

static_assert(std::endian::native == std::endian::little, ".mtex records are written as in memory");

namespace {

using namespace mtex_layout;

size_t align_up(size_t v) { return (v + kAlign - 1) / kAlign * kAlign; }

template <class T>
void put(std::vector<uint8_t>& out, size_t at, const T& v) {
    std::memcpy(out.data() + at, &v, sizeof v);
}

void check_contents(const MtexContents& c) {
    const auto need = [](bool ok, const std::string& what) {
        if (!ok) throw UsageError("serialize_mtex: " + what);
    };
    const size_t F = c.frame_count, V = c.vertex_count;
    need(F > 0, "no frames");
    need(V > 0, "no vertices");
    need(std::isfinite(c.fps) && c.fps > 0, "fps must be positive");
    need(c.metadata.is_object(), "metadata must be a JSON object");
    need(c.metadata.contains("name") && c.metadata["name"].is_string(), "metadata lacks a \"name\" string");
    for (const char* k : {"params", "stats"}) need(c.metadata.contains(k), std::string("metadata lacks \"") + k + "\"");
    need(c.triangles.size() % 3 == 0, "triangle index count is not a multiple of 3");
    need(std::all_of(c.triangles.begin(), c.triangles.end(), [&](uint32_t v) { return v < V; }),
         "triangle index out of range");
    need(c.positions.size() == F * V * 3, "positions size != frame_count * vertex_count * 3");
    need(c.cost.size() == F * F, "cost size != frame_count^2");
    need(c.playable.size() == F, "playable size != frame_count");
    need(c.encoded_frames.size() == F, "encoded_frames size != frame_count");
    need(c.grid_keys.size() == c.grid_steps.size(), "grid_keys and grid_steps differ in size");
    need(c.grid_keys.empty() || (c.grid_keys.size() == F && c.metadata.contains("grid")),
         "delta frames need frame_count keys, frame_count steps and metadata \"grid\"");
    need(c.uv0.empty() || c.uv0.size() == V * 2, "uv0 size != vertex_count * 2");
    need(texcoord_problem(c.uv0).empty(), texcoord_problem(c.uv0));
    if (!c.material.empty()) {
        const std::string e = material_problem(c.material.doc, c.material.image_spans());
        need(e.empty(), "material: " + e);
    }
    if (c.node_transform)
        need(node_matrix_problem(*c.node_transform).empty(),
             "node transform " + node_matrix_problem(*c.node_transform));
    for (const Transition& t : c.transitions)
        need(t.from < F && t.landing < F && t.steps >= 1 && uint8_t(t.kind) <= uint8_t(kLastTransitionKind),
             "transition " + std::to_string(t.from) + "->" + std::to_string(t.landing) + " is invalid");
}

void need_small(const std::string& matl) {
    if (matl.size() > kMaxMaterialJsonBytes)
        throw UsageError("serialize_mtex: material JSON is " + std::to_string(matl.size()) + " bytes, over " +
                         std::to_string(kMaxMaterialJsonBytes));
}

struct Section {
    uint32_t id;
    std::vector<std::span<const uint8_t>> parts;   // concatenated
    size_t size() const {
        size_t n = 0;
        for (auto p : parts) n += p.size();
        return n;
    }
};

template <class T>
std::span<const uint8_t> raw(const std::vector<T>& v) {
    return {reinterpret_cast<const uint8_t*>(v.data()), v.size() * sizeof(T)};
}

}   // namespace

std::vector<uint8_t> serialize_mtex(const MtexContents& c) {
    check_contents(c);
    const uint32_t F = c.frame_count;

    nlohmann::json meta = c.metadata;
    meta["fps"] = c.fps;
    meta["frame_count"] = c.frame_count;
    meta["vertex_count"] = c.vertex_count;
    const std::string meta_text = meta.dump();

    std::vector<Transition> trns = c.transitions;
    std::stable_sort(trns.begin(), trns.end(), [](const Transition& a, const Transition& b) {
        return a.from != b.from ? a.from < b.from : a.landing < b.landing;
    });
    std::vector<uint32_t> tidx(size_t(F) + 1, 0);
    for (const Transition& t : trns) ++tidx[size_t(t.from) + 1];
    for (size_t f = 0; f < F; ++f) tidx[f + 1] += tidx[f];

    std::vector<uint64_t> fofs(size_t(F) + 1, 0);
    for (size_t f = 0; f < F; ++f) fofs[f + 1] = fofs[f] + c.encoded_frames[f].size();
    Section fdrc{kFdrc, {}};
    for (const auto& b : c.encoded_frames) fdrc.parts.push_back(raw(b));

    std::vector<Section> sections = {
        {kMeta, {{reinterpret_cast<const uint8_t*>(meta_text.data()), meta_text.size()}}},
        {kTris, {raw(c.triangles)}},
        {kPos, {raw(c.positions)}},
        {kCost, {raw(c.cost)}},
        {kTrns, {raw(trns)}},
        {kTidx, {raw(tidx)}},
        {kPlay, {raw(c.playable)}},
        {kFofs, {raw(fofs)}},
        fdrc,
        {kTdrc, {raw(c.encoded_topology)}},
    };
    // Delta frames: an offset table and the buffers, for keys and for steps.
    std::vector<uint64_t> gkof, gdof;
    auto blobs = [F](uint32_t ofs_id, uint32_t data_id, const std::vector<std::vector<uint8_t>>& v,
                     std::vector<uint64_t>& ofs, std::vector<Section>& out) {
        ofs.assign(size_t(F) + 1, 0);
        Section data{data_id, {}};
        for (size_t f = 0; f < F; ++f) {
            ofs[f + 1] = ofs[f] + v[f].size();
            data.parts.push_back(raw(v[f]));
        }
        out.push_back({ofs_id, {raw(ofs)}});
        out.push_back(std::move(data));
    };
    if (!c.grid_keys.empty()) {
        blobs(kGkof, kGkey, c.grid_keys, gkof, sections);
        blobs(kGdof, kGdlt, c.grid_steps, gdof, sections);
    }

    // The surface of a glTF source.
    const std::string matl_text = c.material.empty() ? std::string() : c.material.doc.dump();
    if (!c.uv0.empty()) sections.push_back({kUv0, {raw(c.uv0)}});
    if (!c.material.empty()) {
        need_small(matl_text);
        sections.push_back({kMatl, {{reinterpret_cast<const uint8_t*>(matl_text.data()), matl_text.size()}}});
        Section mimg{kMimg, {}};
        for (const auto& img : c.material.images) mimg.parts.push_back(raw(img));
        if (!mimg.parts.empty()) sections.push_back(std::move(mimg));
    }

    if (c.node_transform)
        sections.push_back({kXfrm, {{reinterpret_cast<const uint8_t*>(c.node_transform->data()), 128}}});

    // Lay out: header, table, then each section at the next 64-byte boundary.
    std::vector<size_t> offsets;
    size_t end = kHeaderSize + sections.size() * kTableEntrySize;
    for (const Section& s : sections) {
        offsets.push_back(align_up(end));
        end = offsets.back() + s.size();
    }
    std::vector<uint8_t> out(end, 0);

    std::memcpy(out.data(), kMagic, sizeof kMagic);
    put(out, 8, kMtexFormatVersion);
    put(out, 12, uint32_t(sections.size()));
    put(out, 16, uint64_t(end));
    for (size_t i = 0; i < sections.size(); ++i) {
        const size_t e = kHeaderSize + i * kTableEntrySize;
        put(out, e, sections[i].id);
        put(out, e + 4, uint32_t(0));
        put(out, e + 8, uint64_t(offsets[i]));
        put(out, e + 16, uint64_t(sections[i].size()));
        size_t at = offsets[i];
        for (auto part : sections[i].parts) {
            if (!part.empty()) std::memcpy(out.data() + at, part.data(), part.size());
            at += part.size();
        }
    }
    const ContentHash h = content_hash(std::span<const uint8_t>(out).subspan(kHeaderSize));
    std::memcpy(out.data() + kHashOffset, h.bytes.data(), h.bytes.size());
    return out;
}

}   // namespace motex
