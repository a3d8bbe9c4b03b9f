#include "core/io/base_mesh.h"

#include <cstdio>
#include <span>

#include "core/format/error.h"
#include "core/offline/atomic_file.h"

namespace motex {

namespace {

void append(std::string& out, const char* format, auto... args) {
    char line[160];
    const int n = std::snprintf(line, sizeof line, format, args...);
    out.append(line, size_t(n > 0 ? n : 0));
}

}   // namespace

std::string base_obj_text(const MotionTexture& t, uint32_t frame) {
    if (frame >= t.frame_count())
        throw UsageError("--frame " + std::to_string(frame) + " is not a source frame (the texture has " +
                         std::to_string(t.frame_count()) + ")");
    std::string out;
    out.reserve(size_t(t.vertex_count()) * 40 + t.triangles().size() * 8 + 512);
    append(out, "# motex base mesh of %s: source frame %u, %u vertices, %zu faces\n", t.name().c_str(), frame,
           t.vertex_count(), t.triangles().size() / 3);
    append(out, "# texture version %s, %u source frames at %g fps\n", t.version().c_str(), t.frame_count(),
           double(t.fps()));
    out += "# A PC2 from `motex synth` applies to this mesh as is (vertex order kept, same space).\n";
    out += "# Its samples start at frame 0, one per frame (start 0, sample rate 1). No UVs: the .mtex has none.\n";
    append(out, "o %s\n", t.name().empty() ? "motex" : t.name().c_str());
    const float* p = t.frame(frame);
    for (uint32_t v = 0; v < t.vertex_count(); ++v)
        append(out, "v %.9g %.9g %.9g\n", double(p[3 * v]), double(p[3 * v + 1]), double(p[3 * v + 2]));
    const std::span<const uint32_t> tris = t.triangles();
    for (size_t i = 0; i + 2 < tris.size(); i += 3)
        append(out, "f %u %u %u\n", tris[i] + 1, tris[i + 1] + 1, tris[i + 2] + 1);
    return out;
}

void write_base_obj(const MotionTexture& texture, const std::string& path, uint32_t frame) {
    const std::string text = base_obj_text(texture, frame);
    write_file_atomic(path, {reinterpret_cast<const uint8_t*>(text.data()), text.size()});
}

}   // namespace motex
