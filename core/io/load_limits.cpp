#include "core/io/load_limits.h"

#include <cmath>
#include <cstdio>

#include "core/format/error.h"

namespace motex {

namespace {
std::string number(double v) {
    if (v < 1e15) return std::to_string(uint64_t(v));
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
}
}   // namespace

void check_load_limits(const LoadLimits& l, double frames, double vertices, double seconds, const std::string& source,
                       const std::string& where) {
    if (!(frames >= 0) || !(vertices >= 0) || !(seconds >= 0) || !std::isfinite(seconds))
        throw InputError(source, where, "animation size is not a finite non-negative number");
    if (seconds > l.max_seconds)
        throw InputError(
            source, where,
            "animation lasts " + number(seconds) + " s, more than the limit of " + number(l.max_seconds) + " s");
    if (frames > double(l.max_frames))
        throw InputError(
            source, where,
            "animation has " + number(frames) + " frames, more than the limit of " + number(double(l.max_frames)));
    if (vertices > double(l.max_vertices))
        throw InputError(
            source, where,
            "mesh has " + number(vertices) + " vertices, more than the limit of " + number(double(l.max_vertices)));
    const double bytes = frames * vertices * 12 + frames * frames * 4;
    if (bytes > double(l.max_output_bytes))
        throw InputError(source, where,
                         "animation needs " + number(bytes) +
                             " bytes of positions and cost matrix, more than the limit of " +
                             number(double(l.max_output_bytes)));
}

}   // namespace motex
