#include "core/io/gltf_weights_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "core/offline/atomic_file.h"
#include "core/format/error.h"
#include "core/format/surface.h"

namespace motex {

namespace {

constexpr int kByte = 5120, kFloat = 5126, kUnsignedShort = 5123, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// The BIN chunk and the JSON describing its views and accessors, built together.
struct Bin {
    std::vector<uint8_t> bytes;
    nlohmann::json views = nlohmann::json::array();
    nlohmann::json accessors = nlohmann::json::array();

    // A view of `size` bytes at a 4-aligned offset (every accessor's component fits it).
    int view(const void* data, size_t size, int target = 0, int stride = 0) {
        bytes.resize((bytes.size() + 3) / 4 * 4, 0);
        nlohmann::json v = {{"buffer", 0}, {"byteOffset", bytes.size()}, {"byteLength", size}};
        if (target) v["target"] = target;
        if (stride) v["byteStride"] = stride;
        const auto* p = static_cast<const uint8_t*>(data);
        bytes.insert(bytes.end(), p, p + size);
        views.push_back(std::move(v));
        return int(views.size()) - 1;
    }
    int accessor(nlohmann::json a) {
        accessors.push_back(std::move(a));
        return int(accessors.size()) - 1;
    }
    int accessor(int view, size_t offset, int component, size_t count, const char* type) {
        return accessor({{"bufferView", view},
                         {"byteOffset", offset},
                         {"componentType", component},
                         {"count", count},
                         {"type", type}});
    }
};

// Per-axis bounds of xyz triples (glTF requires them on every POSITION accessor, targets too).
void set_bounds(nlohmann::json& accessor, const float* xyz, size_t vertices) {
    float lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = hi[k] = xyz[k];
    for (size_t v = 0; v < vertices; ++v)
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], xyz[3 * v + k]), hi[k] = std::max(hi[k], xyz[3 * v + k]);
    accessor["min"] = {lo[0], lo[1], lo[2]};
    accessor["max"] = {hi[0], hi[1], hi[2]};
}

// Smooth vertex normals of one frame: area-weighted face normals, unit length. A vertex with
// none (unreferenced, or only degenerate faces) takes `fallback`'s, or +z without one.
void vertex_normals(const float* p, size_t vertices, std::span<const uint32_t> tris, const float* fallback,
                    float* out) {
    std::vector<double> acc(vertices * 3, 0.0);
    for (size_t t = 0; t + 2 < tris.size(); t += 3) {
        const float *a = p + 3 * size_t(tris[t]), *b = p + 3 * size_t(tris[t + 1]), *c = p + 3 * size_t(tris[t + 2]);
        const double e1[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
        const double e2[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
        const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                             e1[0] * e2[1] - e1[1] * e2[0]};
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) acc[3 * size_t(tris[t + size_t(j)]) + size_t(k)] += n[k];
    }
    for (size_t v = 0; v < vertices; ++v) {
        const double* n = &acc[3 * v];
        const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (len > 0 && std::isfinite(len)) {
            for (int k = 0; k < 3; ++k) out[3 * v + size_t(k)] = float(n[k] / len);
        } else if (fallback) {
            std::memcpy(out + 3 * v, fallback + 3 * v, 12);
        } else {
            out[3 * v] = 0, out[3 * v + 1] = 0, out[3 * v + 2] = 1;
        }
    }
}

// The smallest power of two >= m (at least 2^-6, below which int8 steps are finer than
// renormalization shows): a normal target's scale, so its deltas / scale fill [-1, 1].
float pow2_at_least(float m) {
    int e = 0;
    const float f = std::frexp(std::max(m, 1.0f / 64), &e);   // m = f 2^e, f in [0.5, 1)
    return std::ldexp(1.0f, f == 0.5f ? e - 1 : e);
}

// A value in [-1, 1] as glTF's normalized signed byte (v = q / 127).
int8_t snorm8(float v) { return int8_t(std::lround(std::clamp(v, -1.0f, 1.0f) * 127.0f)); }

void check_terms(std::span<const FrameTerms> frames, uint32_t basis_frames) {
    for (size_t k = 0; k < frames.size(); ++k) {
        const FrameTerms& t = frames[k];
        auto bad = [&](const std::string& why) {
            return UsageError("GLB output frame " + std::to_string(k) + ": " + why);
        };
        if (t.count < 1 || t.count > FrameTerms::kMax) throw bad("has " + std::to_string(t.count) + " terms (1..4)");
        for (int i = 0; i < t.count; ++i) {
            const FrameTerm& x = t.term[size_t(i)];
            if (x.frame >= basis_frames) throw bad("source frame " + std::to_string(x.frame) + " is out of range");
            if (i > 0 && x.frame <= t.term[size_t(i) - 1].frame)
                throw bad("source frames are not distinct and ascending");
            if (!(std::fabs(x.weight) <= 1e30f)) throw bad("weight is not finite or over 1e30");
        }
    }
}

void append_u32(std::vector<uint8_t>& out, uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

std::vector<uint8_t> glb_container(const nlohmann::json& gltf, const std::vector<uint8_t>& bin) {
    std::string json = gltf.dump();
    json.resize((json.size() + 3) / 4 * 4, ' ');   // chunks are 4-aligned; JSON pads with spaces
    const size_t bin_size = (bin.size() + 3) / 4 * 4;
    const uint64_t total = 12 + 8 + uint64_t(json.size()) + 8 + bin_size;
    if (total > 0xFFFFFFFFu) throw UsageError("GLB would be " + std::to_string(total) + " bytes, over glTF's 4 GiB");
    std::vector<uint8_t> out;
    out.reserve(size_t(total));
    append_u32(out, 0x46546C67);   // "glTF"
    append_u32(out, 2);
    append_u32(out, uint32_t(total));
    append_u32(out, uint32_t(json.size()));
    append_u32(out, 0x4E4F534A);   // "JSON"
    out.insert(out.end(), json.begin(), json.end());
    append_u32(out, uint32_t(bin_size));
    append_u32(out, 0x004E4942);   // "BIN\0"
    out.insert(out.end(), bin.begin(), bin.end());
    out.resize(size_t(total), 0);
    return out;
}

}   // namespace

std::vector<uint8_t> weights_glb(const GlbBasis& basis, std::span<const FrameTerms> frames, const GlbOptions& options) {
    const uint32_t F = basis.frame_count;
    const size_t V = basis.vertex_count, per = V * 3;
    const std::string name = options.name.empty() ? basis.name : options.name;
    const float fps = options.fps > 0 ? options.fps : basis.fps;
    if (frames.empty()) throw UsageError("a GLB needs at least one output frame");
    if (basis.triangles.empty()) throw UsageError("a GLB needs faces: " + name + " has none");
    if (F < 1 || V < 1) throw UsageError("a GLB needs frames and vertices: " + name + " has none");
    if (F > kMaxGlbSourceFrames)
        throw UsageError(name + " has " + std::to_string(F) + " source frames: a GLB of it would need " +
                         std::to_string(F - 1) + " morph targets, over the " + std::to_string(kMaxGlbSourceFrames) +
                         " source frames three.js can draw (one WebGL2 texture layer per target)");
    if (!(fps > 0) || !std::isfinite(fps)) throw UsageError("GLB fps must be a positive number");
    check_terms(frames, F);
    const size_t targets = F - 1;
    Bin b;

    // Topology: u16 indices when every vertex fits.
    int indices;
    if (V <= 0xFFFF) {
        std::vector<uint16_t> idx(basis.triangles.begin(), basis.triangles.end());
        indices = b.accessor(b.view(idx.data(), idx.size() * 2, kElementArrayBuffer), 0, kUnsignedShort, idx.size(),
                             "SCALAR");
    } else {
        indices = b.accessor(b.view(basis.triangles.data(), basis.triangles.size() * 4, kElementArrayBuffer), 0,
                             kUnsignedInt, basis.triangles.size(), "SCALAR");
    }
    const float* p0 = basis.positions;
    nlohmann::json pos = {
        {"bufferView", b.view(p0, per * 4, kArrayBuffer)}, {"componentType", kFloat}, {"count", V}, {"type", "VEC3"}};
    set_bounds(pos, p0, V);
    nlohmann::json attributes = {{"POSITION", b.accessor(pos)}};

    std::vector<float> n0;
    if (options.normals) {
        n0.resize(per);
        vertex_normals(p0, V, basis.triangles, nullptr, n0.data());
        attributes["NORMAL"] = b.accessor(b.view(n0.data(), per * 4, kArrayBuffer), 0, kFloat, V, "VEC3");
    }
    if (!basis.uv0.empty()) {   // static: no target moves them
        if (basis.uv0.size() != 2 * V || !texcoord_problem(basis.uv0).empty())
            throw UsageError("GLB: " + name + "'s texture coordinates are not 2 finite numbers per vertex");
        attributes["TEXCOORD_0"] = b.accessor(b.view(basis.uv0.data(), V * 8, kArrayBuffer), 0, kFloat, V, "VEC2");
    }
    nlohmann::json primitive = {{"attributes", attributes}, {"indices", indices}, {"mode", 4}};
    nlohmann::json mesh = {{"name", name}};
    nlohmann::json gltf = {{"asset", {{"version", "2.0"}, {"generator", "motex"}}},
                           {"scene", 0},
                           {"scenes", {{{"nodes", {0}}}}},
                           {"nodes", {{{"mesh", 0}, {"name", name}}}}};
    if (options.node_matrix) gltf["nodes"][0]["matrix"] = *options.node_matrix;
    if (basis.material && !basis.material->is_null()) {
        // The document is glTF already (surface.h): textures index "textures", each image a view.
        const nlohmann::json& doc = *basis.material;
        if (const std::string e = material_problem(doc, basis.images); !e.empty())
            throw UsageError("GLB: " + name + "'s material: " + e);
        primitive["material"] = 0;
        // Not `= {x}`: clang (unlike gcc) reads a one-element brace list as a copy of x.
        gltf["materials"] = nlohmann::json::array({doc["material"]});
        if (!doc["textures"].empty()) gltf["textures"] = doc["textures"];
        if (!doc["samplers"].empty()) gltf["samplers"] = doc["samplers"];
        nlohmann::json images = nlohmann::json::array();
        for (size_t i = 0; i < basis.images.size(); ++i)
            images.push_back({{"bufferView", b.view(basis.images[i].data(), basis.images[i].size())},
                              {"mimeType", doc["images"][i]["mimeType"]}});
        if (!images.empty()) gltf["images"] = std::move(images);
    }
    gltf["asset"]["extras"]["motex"] = {{"base_frame", 0}, {"source_frames", F}, {"output_frames", frames.size()}};
    if (!basis.version.empty()) gltf["asset"]["extras"]["motex"]["texture_version"] = basis.version;

    if (targets > 0) {
        // Target t moves frame 0 onto frame t + 1, divided by its scale s_t (key weights are
        // multiplied by it); one view per attribute holds every target.
        std::vector<float> scale(targets, 1.0f);
        std::vector<int8_t> qn;   // int8 normal deltas (KHR_mesh_quantization), 4 bytes per vertex
        std::vector<float> fn;    // or float ones (GlbOptions::float_normals)
        if (options.normals) {
            std::vector<float> n(per);
            if (options.float_normals)
                fn.resize(targets * per);
            else
                qn.assign(targets * V * 4, 0);
            for (size_t t = 0; t < targets; ++t) {
                vertex_normals(basis.positions + (t + 1) * per, V, basis.triangles, n0.data(), n.data());
                for (size_t i = 0; i < per; ++i) n[i] -= n0[i];
                if (options.float_normals) {
                    std::copy(n.begin(), n.end(), fn.begin() + std::ptrdiff_t(t * per));
                    continue;
                }
                float m = 0;
                for (float x : n) m = std::max(m, std::fabs(x));
                scale[t] = pow2_at_least(m);
                for (size_t v = 0; v < V; ++v)
                    for (size_t k = 0; k < 3; ++k) qn[(t * V + v) * 4 + k] = snorm8(n[3 * v + k] / scale[t]);
            }
        }
        std::vector<float> d(targets * per);
        for (size_t t = 0; t < targets; ++t)
            for (size_t i = 0; i < per; ++i)   // a power of two: exact, so w s_t x d / s_t = w x d
                d[t * per + i] = (basis.positions[(t + 1) * per + i] - p0[i]) / scale[t];
        const int dview = b.view(d.data(), d.size() * 4, kArrayBuffer, 12);
        std::vector<nlohmann::json> moved(targets);
        for (size_t t = 0; t < targets; ++t) {
            moved[t] = {{"bufferView", dview},
                        {"byteOffset", t * per * 4},
                        {"componentType", kFloat},
                        {"count", V},
                        {"type", "VEC3"}};
            set_bounds(moved[t], d.data() + t * per, V);
        }
        d = {};
        const int nview = !options.normals ? -1
            : options.float_normals        ? b.view(fn.data(), fn.size() * 4, kArrayBuffer, 12)
                                           : b.view(qn.data(), qn.size(), kArrayBuffer, 4);
        auto normal_target = [&](size_t t) {
            if (options.float_normals) return b.accessor(nview, t * per * 4, kFloat, V, "VEC3");
            nlohmann::json a = {
                {"bufferView", nview}, {"byteOffset", t * V * 4}, {"componentType", kByte}, {"normalized", true},
                {"count", V},          {"type", "VEC3"}};
            return b.accessor(std::move(a));
        };
        if (options.normals && !options.float_normals) {
            gltf["extensionsUsed"] = gltf["extensionsRequired"] = {"KHR_mesh_quantization"};
            gltf["asset"]["extras"]["motex"]["target_scales"] = scale;
        }
        nlohmann::json list = nlohmann::json::array(), names = nlohmann::json::array();
        for (size_t t = 0; t < targets; ++t) {
            nlohmann::json target = {{"POSITION", b.accessor(std::move(moved[t]))}};
            if (nview >= 0) target["NORMAL"] = normal_target(t);
            list.push_back(std::move(target));
            names.push_back("frame_" + std::to_string(t + 1));
        }
        primitive["targets"] = std::move(list);
        mesh["weights"] = std::vector<float>(targets, 0.0f);
        mesh["extras"] = {{"targetNames", std::move(names)}};

        // Keys: frame k at k / fps; its terms on frames > 0 are its non-zero target weights.
        std::vector<float> times(frames.size());
        for (size_t k = 0; k < frames.size(); ++k) times[k] = float(double(k) / double(fps));
        nlohmann::json in = {{"bufferView", b.view(times.data(), times.size() * 4)},
                             {"componentType", kFloat},
                             {"count", times.size()},
                             {"type", "SCALAR"},
                             {"min", {times.front()}},
                             {"max", {times.back()}}};
        const int input = b.accessor(in);
        const size_t values = frames.size() * targets;
        int output;
        if (options.sparse_weights) {
            std::vector<uint32_t> at;
            std::vector<float> w;
            for (size_t k = 0; k < frames.size(); ++k)
                for (const FrameTerm& x : frames[k])
                    if (x.frame > 0 && x.weight != 0)
                        at.push_back(uint32_t(k * targets + x.frame - 1)), w.push_back(x.weight * scale[x.frame - 1]);
            if (values > 0xFFFFFFFFu) throw UsageError("GLB weights: too many keys x targets for u32 sparse indices");
            nlohmann::json out = {{"componentType", kFloat}, {"count", values}, {"type", "SCALAR"}};
            if (!at.empty()) {   // none: an accessor without a view is all zeros
                out["sparse"] = {
                    {"count", at.size()},
                    {"indices", {{"bufferView", b.view(at.data(), at.size() * 4)}, {"componentType", kUnsignedInt}}},
                    {"values", {{"bufferView", b.view(w.data(), w.size() * 4)}}}};
            }
            output = b.accessor(out);
        } else {
            std::vector<float> w(values, 0.0f);
            for (size_t k = 0; k < frames.size(); ++k)
                for (const FrameTerm& x : frames[k])
                    if (x.frame > 0) w[k * targets + x.frame - 1] = x.weight * scale[x.frame - 1];
            output = b.accessor(b.view(w.data(), w.size() * 4), 0, kFloat, values, "SCALAR");
        }
        gltf["animations"] = {{{"name", "frames"},
                               {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}}},
                               {"samplers", {{{"input", input}, {"interpolation", "LINEAR"}, {"output", output}}}}}};
    }
    mesh["primitives"] = nlohmann::json::array({primitive});
    gltf["meshes"] = nlohmann::json::array({mesh});
    gltf["accessors"] = b.accessors;
    gltf["bufferViews"] = b.views;
    gltf["buffers"] = {{{"byteLength", (b.bytes.size() + 3) / 4 * 4}}};
    return glb_container(gltf, b.bytes);
}

std::vector<uint8_t> weights_glb(const MotionTexture& tex, std::span<const FrameTerms> frames,
                                 const GlbOptions& options) {
    GlbBasis basis;
    basis.positions = tex.positions().data();
    basis.frame_count = tex.frame_count();
    basis.vertex_count = tex.vertex_count();
    basis.triangles = tex.triangles();
    basis.name = tex.name();
    basis.fps = tex.fps();
    basis.version = tex.version();
    basis.uv0 = tex.uv0();
    if (!tex.material().is_null()) basis.material = &tex.material();
    basis.images.assign(tex.material_images().begin(), tex.material_images().end());
    return weights_glb(basis, frames, options);
}

void write_weights_glb(const std::string& path, const MotionTexture& tex, std::span<const FrameTerms> frames,
                       const GlbOptions& options) {
    write_file_atomic(path, weights_glb(tex, frames, options));
}

std::vector<uint8_t> glb_bytes(const MeshSequence& seq, const GlbOptions& options) {
    GlbBasis basis;
    basis.positions = seq.positions.data();
    basis.frame_count = seq.frame_count;
    basis.vertex_count = seq.vertex_count;
    basis.triangles = seq.triangles;
    basis.name = seq.name;
    basis.fps = seq.fps;
    basis.uv0 = seq.uv0;
    if (!seq.material.empty()) basis.material = &seq.material.doc;
    basis.images = seq.material.image_spans();
    std::vector<FrameTerms> frames(seq.frame_count);
    for (uint32_t k = 0; k < seq.frame_count; ++k) frames[k] = FrameTerms::source(k);
    return weights_glb(basis, frames, options);
}

void write_glb(const MeshSequence& seq, const std::string& path, const GlbOptions& options) {
    write_file_atomic(path, glb_bytes(seq, options));
}

}   // namespace motex
