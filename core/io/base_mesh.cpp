#include "core/io/base_mesh.h"

#include <cstdio>
#include <span>

#include "core/format/error.h"
#include "core/io/gltf_weights_writer.h"
#include "core/io/output_kind.h"
#include "core/offline/atomic_file.h"

namespace motex {

namespace {

void append(std::string& out, const char* format, auto... args) {
    char line[256];
    const int n = std::snprintf(line, sizeof line, format, args...);
    out.append(line, size_t(n > 0 ? n : 0));
}

// Source frame `frame`'s positions in `space`.
std::vector<float> base_positions(const MotionTexture& t, uint32_t frame, ExportSpace space) {
    if (frame >= t.frame_count())
        throw UsageError("--frame " + std::to_string(frame) + " is not a source frame (the texture has " +
                         std::to_string(t.frame_count()) + ")");
    std::vector<float> p(t.frame(frame), t.frame(frame) + size_t(t.vertex_count()) * 3);
    to_export_space(t, space, p);
    return p;
}

}   // namespace

std::string base_obj_text(const MotionTexture& t, uint32_t frame, ExportSpace space) {
    const std::vector<float> p = base_positions(t, frame, space);
    const bool uv = !t.uv0().empty();
    std::string out;
    out.reserve(size_t(t.vertex_count()) * (uv ? 64 : 40) + t.triangles().size() * (uv ? 16 : 8) + 1024);
    append(out, "# motex base mesh of %s: source frame %u, %u vertices, %zu faces\n", t.name().c_str(), frame,
           t.vertex_count(), t.triangles().size() / 3);
    append(out, "# texture version %s, %u source frames at %g fps\n", t.version().c_str(), t.frame_count(),
           double(t.fps()));
    out += "# A PC2 from `motex synth` applies to this mesh as is (vertex order kept, same space).\n";
    out += "# Its samples start at frame 0, one per frame (start 0, sample rate 1).\n";
    if (const auto m = t.node_transform(); m.empty()) {
        out += "# Space: the texture has no node transform (local space = world space).\n";
    } else {
        append(out, "# Space: %s. The glTF node's world matrix (rows; the object's transform in local space):\n",
               to_string(space));
        for (int r = 0; r < 3; ++r)
            append(out, "#   %.17g %.17g %.17g %.17g\n", m[size_t(r)], m[size_t(4 + r)], m[size_t(8 + r)],
                   m[size_t(12 + r)]);
    }
    out += uv ? "# vt: the texture's TEXCOORD_0 per vertex, v = 1 - glTF's v (OBJ's origin is bottom-left).\n"
              : "# No UVs: the texture has none.\n";
    append(out, "o %s\n", t.name().empty() ? "motex" : t.name().c_str());
    for (uint32_t v = 0; v < t.vertex_count(); ++v)
        append(out, "v %.9g %.9g %.9g\n", double(p[3 * v]), double(p[3 * v + 1]), double(p[3 * v + 2]));
    const std::span<const float> uv0 = t.uv0();
    for (uint32_t v = 0; uv && v < t.vertex_count(); ++v)
        append(out, "vt %.9g %.9g\n", double(uv0[2 * v]), 1.0 - double(uv0[2 * v + 1]));
    const std::span<const uint32_t> tris = t.triangles();
    for (size_t i = 0; i + 2 < tris.size(); i += 3) {
        const uint32_t a = tris[i] + 1, b = tris[i + 1] + 1, c = tris[i + 2] + 1;
        if (uv)
            append(out, "f %u/%u %u/%u %u/%u\n", a, a, b, b, c, c);
        else
            append(out, "f %u %u %u\n", a, b, c);
    }
    return out;
}

std::vector<uint8_t> base_glb_bytes(const MotionTexture& t, uint32_t frame, ExportSpace space) {
    const std::vector<float> p = base_positions(t, frame, space);
    GlbBasis basis;
    basis.positions = p.data();
    basis.frame_count = 1;   // no morph targets, no animation: a static mesh
    basis.vertex_count = t.vertex_count();
    basis.triangles = t.triangles();
    basis.name = t.name();
    basis.fps = t.fps();
    basis.version = t.version();
    basis.uv0 = t.uv0();
    if (!t.material().is_null()) basis.material = &t.material();
    basis.images.assign(t.material_images().begin(), t.material_images().end());
    GlbOptions options;
    if (transforms_positions(t, space)) options.node_matrix = node_matrix(t.node_transform());
    const FrameTerms base = FrameTerms::source(0);
    return weights_glb(basis, std::span<const FrameTerms>(&base, 1), options);
}

void write_base_mesh(const MotionTexture& texture, const std::string& path, uint32_t frame, ExportSpace space) {
    const std::string ext = lower_extension(path);
    if (ext == ".obj") {
        const std::string text = base_obj_text(texture, frame, space);
        write_file_atomic(path, {reinterpret_cast<const uint8_t*>(text.data()), text.size()});
    } else if (ext == ".glb") {
        write_file_atomic(path, base_glb_bytes(texture, frame, space));
    } else {
        throw UsageError("cannot write " + path + ": unsupported base mesh extension '" + ext +
                         "' (supported: .obj, .glb)");
    }
}

}   // namespace motex
