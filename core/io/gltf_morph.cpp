#include "core/io/gltf_morph.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <span>
#include <type_traits>
#include <nlohmann/json.hpp>

#include "core/format/error.h"
#include "core/io/gltf_extensions.h"
#include "core/io/gltf_files.h"
#include "core/io/gltf_node_transform.h"
#include "core/io/gltf_surface.h"
#include "core/io/gltf_weight_track.h"
#include "core/io/load_limits.h"

// libdraco.so exports its own, older tinygltf under the same symbol names and precedes
// libtinygltf.so in the link, so calls into the shared library land in draco's copy, which
// has another class layout (loading fails or crashes). Compile the header's implementation
// here, in a namespace of our own, so the classes and code always match.
#define tinygltf motex_tinygltf
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE   // images are never decoded (gltf_surface.cpp copies a material's bytes)
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE   // gltf_surface.cpp reads a material's own, through the folder checks
#include <tiny_gltf.h>

namespace motex {

namespace {

// ---------------------------------------------------------------- reading

using tinygltf::Model;

std::string indexed(const char* array, size_t i) { return std::string(array) + "[" + std::to_string(i) + "]"; }

// Images are not decoded; a material's are read as bytes by gltf_surface.cpp.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
    return true;
}

// A loaded glTF, its top-level JSON (the material is read from it) and the folder it may read.
struct LoadedModel {
    Model model;
    nlohmann::json top;
    FolderAccess access;
};

// `folder`: where external buffers may be read from ("" : nowhere; data: URIs always work).
LoadedModel load_model(std::span<const uint8_t> bytes, const std::string& file, const std::string& folder) {
    if (bytes.size() > std::numeric_limits<unsigned int>::max())
        throw InputError(file, "", "file is larger than 4 GiB");
    LoadedModel loaded{{}, {}, folder_access(folder, file)};
    FolderAccess& access = loaded.access;
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(skip_image, nullptr);
    loader.SetFsCallbacks(tinygltf::FsCallbacks{folder_file_exists, folder_expand, folder_read, folder_write, &access});
    Model& model = loaded.model;
    std::string err, warn;
    const bool glb = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    loaded.top = gltf_top_level_json(bytes, glb);
    const nlohmann::json& top = loaded.top;
    check_gltf_extensions(top, file);
    const bool ok = glb
        ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), access.root)
        : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                     unsigned(bytes.size()), access.root);
    if (!ok && !access.refused.empty())   // say only that it was refused: nothing about the file named
        throw InputError(file, "buffers",
                         "a buffer's uri names a file outside the glTF's folder (only files next to "
                         "the glTF, or data: URIs, are read)");
    while (!err.empty() && std::isspace((unsigned char)err.back())) err.pop_back();
    if (!ok) {
        // An optional extension's data (a meshopt fallback buffer without bytes) can fail the
        // loader too: name the extensions the file uses that motex does not read.
        const std::string used = unsupported_used_extensions(top);
        throw InputError(file, "",
                         "cannot load glTF: " + (err.empty() ? std::string("unknown error") : err) +
                             (used.empty() ? "" : " (the file uses " + used + ", which motex cannot read)"));
    }
    for (const std::string& ext : model.extensionsRequired)   // also checked before loading
        if (!supported_gltf_extension(ext))
            throw InputError(file, "extensionsRequired", "unsupported required extension " + ext);
    return loaded;
}

// An integer component: normalized, it maps to [0,1] (unsigned) or [-1,1] (signed: -128 and
// -127 both -1, as glTF says); otherwise it keeps its value (KHR_mesh_quantization).
template <class T>
double integer_component(const unsigned char* p, bool normalized) {
    T v;
    std::memcpy(&v, p, sizeof v);
    if (!normalized) return double(v);
    const double x = double(v) / double(std::numeric_limits<T>::max());
    return std::is_signed_v<T> ? std::max(x, -1.0) : x;
}

// One component at `p`, converted to a real number as glTF says.
double component(const unsigned char* p, int type, bool normalized) {
    switch (type) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float v;
            std::memcpy(&v, p, sizeof v);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_BYTE: return integer_component<int8_t>(p, normalized);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return integer_component<uint8_t>(p, normalized);
        case TINYGLTF_COMPONENT_TYPE_SHORT: return integer_component<int16_t>(p, normalized);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return integer_component<uint16_t>(p, normalized);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
            return integer_component<uint32_t>(p, false);           // glTF has no normalized 32-bit ints
        default: return std::numeric_limits<double>::quiet_NaN();   // read_accessor rejects other types first
    }
}

// Bytes [offset, offset + size) of buffer view `view`, bounds-checked against the view and its buffer.
const unsigned char* view_bytes(const Model& m, int view, size_t offset, size_t size, const std::string& file,
                                const std::string& where) {
    if (view < 0 || size_t(view) >= m.bufferViews.size())
        throw InputError(file, where, "buffer view " + std::to_string(view) + " does not exist");
    const tinygltf::BufferView& bv = m.bufferViews[size_t(view)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= m.buffers.size())
        throw InputError(file, indexed("bufferViews", size_t(view)),
                         "buffer " + std::to_string(bv.buffer) + " does not exist");
    const std::vector<unsigned char>& data = m.buffers[size_t(bv.buffer)].data;
    if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset)
        throw InputError(file, indexed("bufferViews", size_t(view)), "extends past the end of its buffer");
    if (offset > bv.byteLength || size > bv.byteLength - offset)
        throw InputError(file, where, "reads past the end of buffer view " + std::to_string(view));
    return data.data() + bv.byteOffset + offset;
}

// Accessor `index` as count x `components` numbers, sparse substitutions applied.
// `max_count`: the most elements this accessor may have (checked before allocating: one
// without a buffer view is all zeros, however large its count).
template <class T>
std::vector<T> read_accessor(const Model& m, int index, int components, const std::string& file, uint64_t max_count) {
    if (index < 0 || size_t(index) >= m.accessors.size())
        throw InputError(file, "", "accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = m.accessors[size_t(index)];
    const std::string where = indexed("accessors", size_t(index));
    if (tinygltf::GetNumComponentsInType(uint32_t(a.type)) != components)
        throw InputError(file, where, "expected " + std::to_string(components) + " components per element");
    const int ct = a.componentType;
    if (ct != TINYGLTF_COMPONENT_TYPE_FLOAT && ct != TINYGLTF_COMPONENT_TYPE_BYTE &&
        ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_SHORT &&
        ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        throw InputError(file, where, "component type " + std::to_string(ct) + " is not allowed in glTF 2.0");
    const int csize = tinygltf::GetComponentSizeInBytes(uint32_t(ct));

    const size_t element = size_t(csize) * size_t(components);
    if (uint64_t(a.count) > max_count)
        throw InputError(file, where,
                         "count " + std::to_string(a.count) + " is above the limit of " + std::to_string(max_count));
    const unsigned char* p = nullptr;
    size_t stride = element;
    if (a.bufferView >= 0 && a.count > 0) {   // bounds first: the data must exist before we allocate for it
        if (size_t(a.bufferView) >= m.bufferViews.size())
            throw InputError(file, where, "buffer view " + std::to_string(a.bufferView) + " does not exist");
        const size_t view_stride = m.bufferViews[size_t(a.bufferView)].byteStride;
        stride = view_stride ? view_stride : element;
        p = view_bytes(m, a.bufferView, a.byteOffset, stride * (a.count - 1) + element, file, where);
    }
    std::vector<T> out(a.count * size_t(components), T(0));   // no buffer view: all zeros
    if (p) {
        for (size_t e = 0; e < a.count; ++e)
            for (int c = 0; c < components; ++c)
                out[e * size_t(components) + size_t(c)] =
                    T(component(p + e * stride + size_t(c) * size_t(csize), ct, a.normalized));
    }
    if (a.sparse.isSparse) {
        const auto& s = a.sparse;
        const int it = s.indices.componentType;
        const int isize = tinygltf::GetComponentSizeInBytes(uint32_t(it));
        if (s.count <= 0 || size_t(s.count) > a.count ||
            (it != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && it != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
             it != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
            throw InputError(file, where + ".sparse", "bad sparse count or index type");
        const unsigned char* idx = view_bytes(m, s.indices.bufferView, size_t(s.indices.byteOffset),
                                              size_t(s.count) * size_t(isize), file, where + ".sparse.indices");
        const unsigned char* val = view_bytes(m, s.values.bufferView, size_t(s.values.byteOffset),
                                              size_t(s.count) * element, file, where + ".sparse.values");
        for (size_t i = 0; i < size_t(s.count); ++i) {
            const double target = component(idx + i * size_t(isize), it, false);
            if (!(target >= 0 && target < double(a.count)))
                throw InputError(file, where + ".sparse.indices", "index " + std::to_string(target) + " out of range");
            for (int c = 0; c < components; ++c)
                out[size_t(target) * size_t(components) + size_t(c)] =
                    T(component(val + i * element + size_t(c) * size_t(csize), ct, a.normalized));
        }
    }
    return out;
}

// What a sampled frame needs: the morph basis, the faces and the node's transform.
struct MorphSource {
    std::vector<float> base;                   // vertices x 3
    std::vector<std::vector<float>> targets;   // per target: vertices x 3 displacements
    std::vector<uint32_t> triangles;
    NodeMatrix world = kIdentityMatrix;
    WeightTrack track;
    std::string name;         // the file's stem, like the other readers
    std::vector<float> uv0;   // TEXCOORD_0 of the primitive, or empty
    SurfaceMaterial material;
};

// The primitive's TEXCOORD_0 (float, or integers: normalized u8 / u16, KHR_mesh_quantization's
// others), one per POSITION vertex, and its material (core/io/gltf_surface.h).
void read_surface(LoadedModel& loaded, const tinygltf::Primitive& prim, const std::string& prim_where,
                  const std::string& file, const LoadLimits& limits, MorphSource& src) {
    const Model& m = loaded.model;
    const size_t vertices = src.base.size() / 3;
    if (auto uv = prim.attributes.find("TEXCOORD_0"); uv != prim.attributes.end()) {
        const std::string where = prim_where + ".attributes.TEXCOORD_0";
        if (uv->second >= 0 && size_t(uv->second) < m.accessors.size() &&
            m.accessors[size_t(uv->second)].componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            throw InputError(file, where, "texture coordinates cannot be unsigned int");
        src.uv0 = read_accessor<float>(m, uv->second, 2, file, limits.max_vertices);
        if (src.uv0.size() != 2 * vertices)
            throw InputError(
                file, where,
                "has " + std::to_string(src.uv0.size() / 2) + " elements, POSITION has " + std::to_string(vertices));
        if (const std::string e = texcoord_problem(src.uv0); !e.empty()) throw InputError(file, where, e);
    }
    if (prim.material < 0) return;
    const GltfViewBytes view = [&](int v, const std::string& where) -> std::span<const uint8_t> {
        if (v < 0 || size_t(v) >= m.bufferViews.size())
            throw InputError(file, where, "buffer view " + std::to_string(v) + " does not exist");
        const size_t n = m.bufferViews[size_t(v)].byteLength;
        return {view_bytes(m, v, 0, n, file, where), n};
    };
    src.material = read_gltf_material(loaded.top, prim.material, !src.uv0.empty(), file, loaded.access, view,
                                      limits.max_image_bytes);
}

MorphSource load_morph_source(std::span<const uint8_t> bytes, const std::string& file, const std::string& folder,
                              const LoadLimits& limits) {
    LoadedModel loaded = load_model(bytes, file, folder);
    const Model& m = loaded.model;
    MorphSource src;
    src.name = std::filesystem::path(file).stem().string();

    // The first primitive with POSITION morph targets.
    int mesh = -1;
    const tinygltf::Primitive* prim = nullptr;
    std::string prim_where;
    for (size_t i = 0; i < m.meshes.size() && !prim; ++i)
        for (size_t p = 0; p < m.meshes[i].primitives.size() && !prim; ++p)
            for (const auto& target : m.meshes[i].primitives[p].targets)
                if (target.count("POSITION")) {
                    mesh = int(i), prim = &m.meshes[i].primitives[p];
                    prim_where = indexed("meshes", i) + "." + indexed("primitives", p);
                    break;
                }
    if (!prim) throw InputError(file, "", "no mesh primitive with POSITION morph targets");
    if (prim->mode != TINYGLTF_MODE_TRIANGLES)
        throw InputError(file, prim_where,
                         "primitive mode " + std::to_string(prim->mode) + " is not supported (triangles only)");

    auto position = prim->attributes.find("POSITION");
    if (position == prim->attributes.end()) throw InputError(file, prim_where, "primitive has no POSITION");
    src.base = read_accessor<float>(m, position->second, 3, file, limits.max_vertices);
    const size_t vertices = src.base.size() / 3;
    if (vertices == 0) throw InputError(file, prim_where, "primitive has no vertices");
    // Each target is a full copy of the positions: bound them together before reading them.
    if (double(prim->targets.size()) * double(vertices) * 12 > double(limits.max_output_bytes))
        throw InputError(file, prim_where,
                         std::to_string(prim->targets.size()) + " morph targets of " + std::to_string(vertices) +
                             " vertices exceed the limit of " + std::to_string(limits.max_output_bytes) + " bytes");
    for (const auto& target : prim->targets) {
        auto p = target.find("POSITION");
        src.targets.push_back(p == target.end() ? std::vector<float>(src.base.size(), 0.0f)
                                                : read_accessor<float>(m, p->second, 3, file, limits.max_vertices));
        if (src.targets.back().size() != src.base.size())
            throw InputError(file, prim_where,
                             "morph target " + std::to_string(src.targets.size() - 1) +
                                 " has a different vertex count than POSITION");
    }

    read_surface(loaded, *prim, prim_where, file, limits, src);

    if (prim->indices >= 0) {
        std::vector<double> idx = read_accessor<double>(m, prim->indices, 1, file, 12 * limits.max_vertices);
        if (m.accessors[size_t(prim->indices)].componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
            m.accessors[size_t(prim->indices)].normalized)
            throw InputError(file, indexed("accessors", size_t(prim->indices)), "indices must be unsigned integers");
        for (double i : idx) {
            if (!(i >= 0 && i < double(vertices)))
                throw InputError(file, indexed("accessors", size_t(prim->indices)),
                                 "vertex index " + std::to_string(i) + " out of range");
            src.triangles.push_back(uint32_t(i));
        }
    } else {
        for (uint32_t i = 0; i < vertices; ++i) src.triangles.push_back(i);
    }
    if (src.triangles.size() % 3 != 0) throw InputError(file, prim_where, "index count is not a multiple of 3");

    // The node showing the mesh, and the animation of that node's weights.
    int node = -1;
    for (size_t i = 0; i < m.nodes.size() && node < 0; ++i)
        if (m.nodes[i].mesh == mesh) node = int(i);
    if (node < 0) throw InputError(file, indexed("meshes", size_t(mesh)), "no node uses this mesh");
    if (m.nodes[size_t(node)].skin >= 0)
        throw InputError(file, indexed("nodes", size_t(node)), "skinned meshes are not supported");
    src.world = gltf_world_matrix(m, node, file);

    const tinygltf::AnimationSampler* sampler = nullptr;
    std::string sampler_where;
    for (size_t a = 0; a < m.animations.size() && !sampler; ++a)
        for (const tinygltf::AnimationChannel& c : m.animations[a].channels)
            if (c.target_node == node && c.target_path == "weights") {
                if (c.sampler < 0 || size_t(c.sampler) >= m.animations[a].samplers.size())
                    throw InputError(file, indexed("animations", a), "channel refers to a missing sampler");
                sampler = &m.animations[a].samplers[size_t(c.sampler)];
                sampler_where = indexed("animations", a) + "." + indexed("samplers", size_t(c.sampler));
                break;
            }
    if (!sampler) throw InputError(file, indexed("nodes", size_t(node)), "no animation of this node's morph weights");

    WeightTrack& track = src.track;
    track.targets = src.targets.size();
    if (sampler->interpolation == "LINEAR")
        track.kind = WeightTrack::Kind::Linear;
    else if (sampler->interpolation == "STEP")
        track.kind = WeightTrack::Kind::Step;
    else if (sampler->interpolation == "CUBICSPLINE")
        track.kind = WeightTrack::Kind::Cubic;
    else
        throw InputError(file, sampler_where, "unknown interpolation " + sampler->interpolation);
    // Keys: at most one per output frame and target plus slack.
    const uint64_t max_keys = limits.max_frames * 4 + limits.max_vertices;
    track.times = read_accessor<float>(m, sampler->input, 1, file, max_keys);
    track.values =
        read_accessor<float>(m, sampler->output, 1, file, max_keys * 3 * std::max<uint64_t>(track.targets, 1));
    if (track.times.empty()) throw InputError(file, sampler_where, "animation has no keys");
    for (size_t k = 0; k < track.times.size(); ++k)
        if (!std::isfinite(track.times[k]) || track.times[k] < 0 || (k > 0 && track.times[k] < track.times[k - 1]))
            throw InputError(file, indexed("accessors", size_t(sampler->input)),
                             "key times must be finite, non-negative and increasing");
    const size_t per_key = track.targets * (track.kind == WeightTrack::Kind::Cubic ? 3 : 1);
    if (track.values.size() != track.times.size() * per_key)
        throw InputError(file, sampler_where,
                         "output has " + std::to_string(track.values.size()) + " values, expected " +
                             std::to_string(track.times.size()) + " keys x " + std::to_string(per_key));
    return src;
}

MeshSequence sample(const MorphSource& src, const std::vector<double>& times, float fps) {
    MeshSequence seq;
    seq.name = src.name;
    seq.fps = fps;
    seq.vertex_count = uint32_t(src.base.size() / 3);
    seq.frame_count = uint32_t(times.size());
    seq.triangles = src.triangles;
    seq.uv0 = src.uv0;
    seq.material = src.material;
    if (src.world != kIdentityMatrix) seq.node_transform = src.world;   // positions are world space
    seq.positions.resize(times.size() * src.base.size());
    std::vector<double> p(src.base.size());
    for (size_t f = 0; f < times.size(); ++f) {
        const std::vector<double> w = src.track.at(times[f]);
        std::copy(src.base.begin(), src.base.end(), p.begin());
        for (size_t t = 0; t < w.size(); ++t)
            if (w[t] != 0)   // most weights are zero in per-frame morph animations
                for (size_t i = 0; i < p.size(); ++i) p[i] += w[t] * src.targets[t][i];
        float* out = seq.frame(uint32_t(f));
        const NodeMatrix& m = src.world;
        for (size_t v = 0; v < p.size(); v += 3)   // summed as glm's dmat4 * dvec4 did: the same floats
            for (size_t r = 0; r < 3; ++r)
                out[v + r] = float((m[r] * p[v] + m[4 + r] * p[v + 1]) + (m[8 + r] * p[v + 2] + m[12 + r] * 1.0));
    }
    return seq;
}

}   // namespace

MeshSequence read_gltf_morph_bytes(std::span<const uint8_t> bytes, const std::string& name, const std::string& folder,
                                   float fps, const LoadLimits& limits) {
    if (!(fps > 0) || !std::isfinite(fps)) throw UsageError("fps must be a positive number");
    MorphSource src = load_morph_source(bytes, name, folder, limits);
    // Every k / fps up to the last key; the small margin keeps a last key stored as a rounded float.
    // Checked in double before any size_t conversion: a key at 3e38 s is not a frame count.
    const double last = src.track.times.back();
    const double frame_count = std::floor(last * fps + 1e-3) + 1;
    check_load_limits(limits, frame_count, double(src.base.size() / 3), last, name, "animation");
    const size_t frames = size_t(frame_count);
    std::vector<double> times(frames);
    for (size_t k = 0; k < frames; ++k) times[k] = double(float(k) / fps);   // as write_glb stores them
    return sample(src, times, fps);
}

MeshSequence read_gltf_morph(const std::string& path, float fps, const LoadLimits& limits) {
    if (!(fps > 0) || !std::isfinite(fps)) throw UsageError("fps must be a positive number");
    const std::vector<uint8_t> bytes = read_file_bytes(path);
    return read_gltf_morph_bytes(bytes, path,
                                 std::filesystem::path(path).parent_path().empty()
                                     ? std::string(".")
                                     : std::filesystem::path(path).parent_path().string(),
                                 fps, limits);
}

MeshSequence read_gltf_morph(const std::string& path, const std::vector<double>& times, float fps) {
    if (!(fps > 0) || !std::isfinite(fps)) throw UsageError("fps must be a positive number");
    const LoadLimits limits;
    check_load_limits(limits, double(times.size()), 0, 0, path);
    const std::vector<uint8_t> bytes = read_file_bytes(path);
    const auto folder = std::filesystem::path(path).parent_path();
    return sample(load_morph_source(bytes, path, folder.empty() ? "." : folder.string(), limits), times, fps);
}

}   // namespace motex
