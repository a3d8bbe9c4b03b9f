#include "core/io/pc2.h"

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/format/error.h"
#include "core/io/obj_sequence.h"
#include "core/offline/atomic_file.h"

namespace motex {

namespace {

static_assert(std::endian::native == std::endian::little, "PC2 is little-endian; add byte swapping");

constexpr char kMagic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr size_t kHeaderBytes = 32;

struct Header {
    char magic[12];
    int32_t version;
    int32_t points;
    float start_frame;
    float sample_rate;
    int32_t samples;
};
static_assert(sizeof(Header) == kHeaderBytes);

}   // namespace

MeshSequence read_pc2(const std::string& pc2_path, const std::string& topology_obj, float fps) {
    std::ifstream in(pc2_path, std::ios::binary);
    if (!in) throw InputError(pc2_path, "", std::string("cannot open: ") + std::strerror(errno));
    std::error_code ec;
    const uint64_t size = std::filesystem::file_size(pc2_path, ec);
    if (ec) throw InputError(pc2_path, "", "cannot read: " + ec.message());
    if (size < kHeaderBytes)
        throw InputError(
            pc2_path, InputError::at_offset(size),
            "truncated header: expected " + std::to_string(kHeaderBytes) + " bytes, file has " + std::to_string(size));
    Header h;
    in.read(reinterpret_cast<char*>(&h), kHeaderBytes);
    if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0)
        throw InputError(pc2_path, InputError::at_offset(0), "not a PC2 file (magic is not \"POINTCACHE2\")");
    if (h.version != 1)
        throw InputError(pc2_path, InputError::at_offset(12),
                         "unsupported version " + std::to_string(h.version) + " (expected 1)");
    if (h.points <= 0)
        throw InputError(pc2_path, InputError::at_offset(16), "bad point count " + std::to_string(h.points));
    if (!std::isfinite(h.start_frame)) throw InputError(pc2_path, InputError::at_offset(20), "non-finite start frame");
    if (!(h.sample_rate > 0) || !std::isfinite(h.sample_rate))
        throw InputError(pc2_path, InputError::at_offset(24), "sample rate must be a positive number");
    if (h.samples <= 0)
        throw InputError(pc2_path, InputError::at_offset(28), "bad sample count " + std::to_string(h.samples));

    const uint64_t floats = uint64_t(h.samples) * uint64_t(h.points) * 3;
    const uint64_t expected = kHeaderBytes + floats * 4;
    if (size < expected)
        throw InputError(pc2_path, InputError::at_offset(size),
                         "truncated: " + std::to_string(h.samples) + " samples x " + std::to_string(h.points) +
                             " points need " + std::to_string(expected) + " bytes, file has " + std::to_string(size));
    if (size > expected)
        throw InputError(
            pc2_path, InputError::at_offset(expected),
            "trailing data: expected " + std::to_string(expected) + " bytes, file has " + std::to_string(size));

    MeshSequence topology = read_obj(topology_obj);
    if (topology.vertex_count != uint32_t(h.points))
        throw InputError(pc2_path, "",
                         "has " + std::to_string(h.points) + " points, topology " + topology_obj + " has " +
                             std::to_string(topology.vertex_count) + " vertices");

    MeshSequence seq;
    seq.name = std::filesystem::path(pc2_path).stem().string();
    seq.fps = fps;   // the header's sample rate is a frame step, not a time base
    seq.vertex_count = uint32_t(h.points);
    seq.frame_count = uint32_t(h.samples);
    seq.triangles = std::move(topology.triangles);
    seq.positions.resize(floats);
    if (!in.read(reinterpret_cast<char*>(seq.positions.data()), std::streamsize(floats * 4)))
        throw InputError(pc2_path, InputError::at_offset(kHeaderBytes + uint64_t(in.gcount())), "read failed");
    for (size_t i = 0; i < seq.positions.size(); ++i)
        if (!std::isfinite(seq.positions[i]))
            throw InputError(pc2_path, InputError::at_offset(kHeaderBytes + i * 4),
                             "non-finite coordinate (frame " + std::to_string(i / seq.floats_per_frame()) +
                                 ", vertex " + std::to_string(i % seq.floats_per_frame() / 3) + ")");
    return seq;
}

std::vector<uint8_t> pc2_bytes(const MeshSequence& seq) {
    Header h;
    std::memcpy(h.magic, kMagic, sizeof kMagic);
    h.version = 1;
    h.points = int32_t(seq.vertex_count);
    h.start_frame = 0;
    h.sample_rate = 1;
    h.samples = int32_t(seq.frame_count);
    std::vector<uint8_t> out(sizeof h + seq.positions.size() * sizeof(float));
    std::memcpy(out.data(), &h, sizeof h);
    std::memcpy(out.data() + sizeof h, seq.positions.data(), seq.positions.size() * sizeof(float));
    return out;
}

void write_pc2(const MeshSequence& seq, const std::string& path) { write_file_atomic(path, pc2_bytes(seq)); }

}   // namespace motex
