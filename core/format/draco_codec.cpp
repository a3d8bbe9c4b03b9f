#include "core/format/draco_codec.h"

#include <cstring>
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <draco/point_cloud/point_cloud.h>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "core/format/error.h"

namespace motex {

namespace {

void check_settings(const DracoSettings& s) {
    if (s.quantization_bits < 0 || s.quantization_bits > 30)
        throw UsageError("Draco quantization bits must be 0..30, got " + std::to_string(s.quantization_bits));
    if (s.speed < 0 || s.speed > 10) throw UsageError("Draco speed must be 0..10, got " + std::to_string(s.speed));
}

// One xyz POSITION attribute of float32 (positions) or int32 (grid coordinates), identity-mapped:
// point i is vertex i, no deduplication.
template <class T>
void add_positions(draco::PointCloud& pc, const T* xyz, uint32_t vertex_count) {
    static_assert(std::is_same_v<T, float> || std::is_same_v<T, int32_t>);
    constexpr draco::DataType type = std::is_same_v<T, float> ? draco::DT_FLOAT32 : draco::DT_INT32;
    pc.set_num_points(vertex_count);
    draco::GeometryAttribute ga;
    ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, type, false, sizeof(T) * 3, 0);
    const int id = pc.AddAttribute(ga, /*identity_mapping=*/true, vertex_count);
    if (id < 0) throw std::runtime_error("Draco: cannot add the position attribute");
    // Identity mapping + packed xyz: the attribute buffer is exactly our array, so one copy
    // does what SetAttributeValue per point would.
    if (vertex_count > 0) pc.attribute(id)->buffer()->Write(0, xyz, size_t(vertex_count) * 3 * sizeof(T));
}

void add_faces(draco::Mesh& mesh, uint32_t vertex_count, std::span<const uint32_t> triangles) {
    if (triangles.size() % 3 != 0)
        throw UsageError("triangle index count " + std::to_string(triangles.size()) + " is not a multiple of 3");
    const size_t faces = triangles.size() / 3;
    mesh.SetNumFaces(faces);
    for (size_t f = 0; f < faces; ++f) {
        draco::Mesh::Face face;
        for (int c = 0; c < 3; ++c) {
            const uint32_t v = triangles[3 * f + c];
            if (v >= vertex_count)
                throw UsageError("face " + std::to_string(f) + " uses vertex " + std::to_string(v) + " but there are " +
                                 std::to_string(vertex_count));
            face[c] = draco::PointIndex(v);
        }
        mesh.SetFace(draco::FaceIndex(uint32_t(f)), face);
    }
}

draco::Encoder make_encoder(const DracoSettings& s, int method, uint32_t vertex_count) {
    draco::Encoder enc;
    // Draco 1.5.5 crashes computing quantization parameters of an empty attribute.
    if (s.quantization_bits > 0 && vertex_count > 0)
        enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, s.quantization_bits);
    enc.SetSpeedOptions(s.speed, s.speed);
    enc.SetEncodingMethod(method);
    return enc;
}

std::vector<uint8_t> to_bytes(const draco::EncoderBuffer& buf) {
    const auto* p = reinterpret_cast<const uint8_t*>(buf.data());
    return std::vector<uint8_t>(p, p + buf.size());
}

[[noreturn]] void fail(const char* what, const draco::Status& st) {
    throw std::runtime_error(std::string("Draco ") + what + ": " + st.error_msg_string());
}

std::vector<uint8_t> encode_mesh(const float* positions, uint32_t vertex_count, std::span<const uint32_t> triangles,
                                 const DracoSettings& s, int method) {
    check_settings(s);
    draco::Mesh mesh;
    add_positions(mesh, positions, vertex_count);
    add_faces(mesh, vertex_count, triangles);
    draco::Encoder enc = make_encoder(s, method, vertex_count);
    draco::EncoderBuffer buf;
    const draco::Status st = enc.EncodeMeshToBuffer(mesh, &buf);
    if (!st.ok()) fail("mesh encoding failed", st);
    return to_bytes(buf);
}

const draco::PointAttribute& position_attribute(const draco::PointCloud& pc) {
    const draco::PointAttribute* att = pc.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (!att || att->num_components() != 3)
        throw std::runtime_error("Draco data has no 3-component position attribute");
    return *att;
}

// Positions as T (float, or int32 grid values), vertex order. What we encode decodes to an
// identity-mapped packed attribute of type `packed`: copied in one go; anything else converts.
constexpr uint64_t kMaxPoints = uint64_t(1) << 22;   // 4.2M vertices (50 MB a frame): not streamable

template <class T>
std::vector<T> read_values(const draco::PointCloud& pc, draco::DataType packed) {
    const uint32_t n = pc.num_points();
    // The header checks below parse only the encodings we write; a crafted stream they do not
    // parse can decode with a point count in the hundreds of millions while its attribute holds a
    // few values: refuse before allocating that many (fuzz_weights found it: a 6.6 GB malloc).
    if (n > kMaxPoints)
        throw std::runtime_error("Draco data claims " + std::to_string(n) + " points, over the limit of " +
                                 std::to_string(kMaxPoints));
    std::vector<T> out(size_t(n) * 3);
    if (n == 0) return out;
    const draco::PointAttribute& att = position_attribute(pc);
    if (att.is_mapping_identity() && att.data_type() == packed && att.byte_stride() == 3 * sizeof(T) &&
        att.byte_offset() == 0 && att.size() >= n && att.buffer()->data_size() >= size_t(n) * 3 * sizeof(T)) {
        std::memcpy(out.data(), att.buffer()->data(), size_t(n) * 3 * sizeof(T));
        return out;
    }
    for (uint32_t i = 0; i < n; ++i) {
        const draco::AttributeValueIndex avi = att.mapped_index(draco::PointIndex(i));
        if (avi.value() >= att.size() || !att.ConvertValue<T>(avi, 3, &out[size_t(i) * 3]))
            throw std::runtime_error("Draco data: position of point " + std::to_string(i) + " is unreadable");
    }
    return out;
}

std::vector<float> read_positions(const draco::PointCloud& pc) { return read_values<float>(pc, draco::DT_FLOAT32); }

// Draco trusts the counts in its stream: a corrupt point or face count makes it allocate
// gigabytes before it notices the data is short. So read those counts from the headers we
// write (sequential point cloud and mesh, bitstream 2.2+) and refuse absurd ones first.
constexpr uint64_t kMaxFaces = uint64_t(1) << 23;

bool read_varint(std::span<const uint8_t> d, size_t& at, uint64_t& out) {
    out = 0;
    for (int shift = 0; shift < 64 && at < d.size(); shift += 7) {
        const uint8_t b = d[at++];
        out |= uint64_t(b & 0x7f) << shift;
        if (!(b & 0x80)) return true;
    }
    return false;
}

void check_counts(std::span<const uint8_t> d) {
    // Header: "DRACO", major, minor, geometry type, method, u16 flags.
    constexpr size_t kHeader = 11;
    if (d.size() < kHeader || std::memcmp(d.data(), "DRACO", 5) != 0) return;   // Draco reports it
    const uint8_t major = d[5], minor = d[6], type = d[7], method = d[8];
    const bool has_metadata = (d[9] | d[10] << 8) & 0x8000;
    if (major != 2 || minor < 2 || has_metadata || method != 0) return;   // not a layout we write
    uint64_t points = 0, faces = 0;
    size_t at = kHeader;
    if (type == draco::POINT_CLOUD) {
        if (d.size() < at + 4) return;
        int32_t n;
        std::memcpy(&n, d.data() + at, 4);
        points = n < 0 ? UINT64_MAX : uint64_t(n);
    } else if (type == draco::TRIANGULAR_MESH) {
        if (!read_varint(d, at, faces) || !read_varint(d, at, points)) return;
    }
    if (points > kMaxPoints || faces > kMaxFaces)
        throw std::runtime_error("Draco data claims " + std::to_string(points) + " points and " +
                                 std::to_string(faces) + " faces: corrupt");
}

struct Decoded {
    std::unique_ptr<draco::PointCloud> pc;
    const draco::Mesh* mesh = nullptr;   // pc viewed as a mesh, when it is one
};

Decoded decode_unchecked(std::span<const uint8_t> data) {
    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(data.data()), data.size());
    auto type = draco::Decoder::GetEncodedGeometryType(&in);
    if (!type.ok()) fail("decoding failed", type.status());
    draco::Decoder dec;
    Decoded d;
    if (type.value() == draco::TRIANGULAR_MESH) {
        auto m = dec.DecodeMeshFromBuffer(&in);
        if (!m.ok()) fail("decoding failed", m.status());
        d.mesh = m.value().get();
        d.pc = std::move(m).value();
    } else if (type.value() == draco::POINT_CLOUD) {
        auto p = dec.DecodePointCloudFromBuffer(&in);
        if (!p.ok()) fail("decoding failed", p.status());
        d.pc = std::move(p).value();
    } else {
        throw std::runtime_error("Draco data holds an unsupported geometry type");
    }
    if (!d.pc) throw std::runtime_error("Draco decoding returned nothing");
    return d;
}

Decoded decode(std::span<const uint8_t> data) {
    if (data.empty()) throw std::runtime_error("Draco data is empty");
    check_counts(data);
    try {
        return decode_unchecked(data);
    } catch (const std::bad_alloc&) {
        throw std::runtime_error("Draco data asks for more memory than is available: corrupt?");
    } catch (const std::length_error&) {
        throw std::runtime_error("Draco data asks for an impossible allocation: corrupt");
    }
}

}   // namespace

std::vector<uint8_t> encode_frame(const float* positions, uint32_t vertex_count, const DracoSettings& s) {
    check_settings(s);
    draco::PointCloud pc;
    add_positions(pc, positions, vertex_count);
    draco::Encoder enc = make_encoder(s, draco::POINT_CLOUD_SEQUENTIAL_ENCODING, vertex_count);
    draco::EncoderBuffer buf;
    const draco::Status st = enc.EncodePointCloudToBuffer(pc, &buf);
    if (!st.ok()) fail("frame encoding failed", st);
    return to_bytes(buf);
}

std::vector<uint8_t> encode_int_frame(const int32_t* values, uint32_t vertex_count, int speed) {
    check_settings(DracoSettings{0, speed});
    draco::PointCloud pc;
    add_positions(pc, values, vertex_count);
    draco::Encoder enc;
    enc.SetSpeedOptions(speed, speed);
    enc.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
    draco::EncoderBuffer buf;
    const draco::Status st = enc.EncodePointCloudToBuffer(pc, &buf);
    if (!st.ok()) fail("integer frame encoding failed", st);
    return to_bytes(buf);
}

std::vector<uint8_t> encode_topology(const float* positions, uint32_t vertex_count, std::span<const uint32_t> triangles,
                                     const DracoSettings& s) {
    // Draco cannot decode a sequential mesh without faces; a point cloud says the same thing.
    if (triangles.empty()) return encode_frame(positions, vertex_count, s);
    return encode_mesh(positions, vertex_count, triangles, s, draco::MESH_SEQUENTIAL_ENCODING);
}

std::vector<uint8_t> encode_mesh_edgebreaker(const float* positions, uint32_t vertex_count,
                                             std::span<const uint32_t> triangles, const DracoSettings& s) {
    return encode_mesh(positions, vertex_count, triangles, s, draco::MESH_EDGEBREAKER_ENCODING);
}

std::vector<float> decode_positions(std::span<const uint8_t> draco) { return read_positions(*decode(draco).pc); }

std::vector<int32_t> decode_int_positions(std::span<const uint8_t> draco) {
    Decoded d = decode(draco);
    if (d.pc->num_points() > 0 && position_attribute(*d.pc).data_type() != draco::DT_INT32)
        throw std::runtime_error("Draco data holds quantized float positions, not grid integers");
    return read_values<int32_t>(*d.pc, draco::DT_INT32);
}

DecodedMesh decode_mesh(std::span<const uint8_t> draco) {
    Decoded d = decode(draco);
    DecodedMesh out;
    out.positions = read_positions(*d.pc);
    if (d.mesh) {
        const uint32_t n = d.pc->num_points();
        out.triangles.resize(size_t(d.mesh->num_faces()) * 3);
        for (uint32_t f = 0; f < d.mesh->num_faces(); ++f) {
            const auto& face = d.mesh->face(draco::FaceIndex(f));
            for (int c = 0; c < 3; ++c) {
                const uint32_t v = face[c].value();
                if (v >= n) throw std::runtime_error("Draco mesh: face " + std::to_string(f) + " index out of range");
                out.triangles[size_t(f) * 3 + c] = v;
            }
        }
    }
    return out;
}

}   // namespace motex
