#include "core/demo.h"

#include <cmath>
#include <algorithm>

#include "core/error.h"

namespace motex {

namespace {

// Closed-form motion only (no random numbers): the same name and length give the same bytes.
constexpr double kPi = 3.14159265358979323846;
constexpr float kFps = 30.0f;

struct Vec3 {
    double x, y, z;
};
Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }

MeshSequence empty_sequence(const char* name, int frames, size_t vertices) {
    MeshSequence seq;
    seq.name = name;
    seq.fps = kFps;
    seq.frame_count = uint32_t(frames);
    seq.vertex_count = uint32_t(vertices);
    seq.positions.resize(size_t(frames) * vertices * 3);
    return seq;
}

void store(float* frame, size_t v, Vec3 p) {
    frame[3 * v] = float(p.x), frame[3 * v + 1] = float(p.y), frame[3 * v + 2] = float(p.z);
}

// Two triangles for the quad a b c d (counter-clockwise).
void add_quad(std::vector<uint32_t>& tris, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
    tris.insert(tris.end(), {a, b, c, a, c, d});
}

// ---------------------------------------------------------------- flag

// A cloth hanging from a pole along its left edge, in wind blowing along +x.
MeshSequence make_flag(int frames) {
    constexpr int kCols = 40, kRows = 24, kPoleSides = 8;
    constexpr double kLength = 1.6, kHeight = 1.0, kTop = 2.0, kPoleRadius = 0.025, kPoleTop = 2.1;
    MeshSequence seq = empty_sequence("flag", frames, size_t(kCols) * kRows + 2 * kPoleSides);

    for (int r = 0; r + 1 < kRows; ++r)
        for (int c = 0; c + 1 < kCols; ++c) {
            const uint32_t a = uint32_t(r * kCols + c);
            add_quad(seq.triangles, a, a + 1, a + 1 + kCols, a + kCols);
        }
    const uint32_t pole = uint32_t(kCols * kRows);
    for (uint32_t s = 0; s < kPoleSides; ++s) {
        const uint32_t n = (s + 1) % kPoleSides;
        add_quad(seq.triangles, pole + s, pole + n, pole + kPoleSides + n, pole + kPoleSides + s);
    }

    // Waves travel away from the pole; their frequencies are incommensurate and a slow gust
    // modulates them, so no two frames of the clip repeat and its end does not meet its start.
    struct Wave { double amplitude, wavenumber, omega, skew; };
    const Wave waves[] = {{1.0, 7.0, 5.3, 0.6}, {0.45, 11.0, 5.3 * std::sqrt(2.0), -1.1}, {0.2, 16.0, 5.3 * 1.618034, 2.3}};
    for (int f = 0; f < frames; ++f) {
        const double t = f / double(kFps);
        const double gust = 0.7 + 0.3 * std::sin(2 * kPi * 0.11 * t + 0.5);
        float* out = seq.frame(uint32_t(f));
        for (int r = 0; r < kRows; ++r)
            for (int c = 0; c < kCols; ++c) {
                const double u = c / double(kCols - 1), v = r / double(kRows - 1);   // u: distance from the pole
                double wave = 0;
                for (const Wave& w : waves) wave += w.amplitude * std::sin(w.wavenumber * u - w.omega * t + w.skew * v);
                const double flutter = 0.11 * std::pow(u, 1.2) * gust;   // the pinned edge stays put
                const double droop = 0.08 * u * u * (1.2 - gust);        // the free end sags as the wind drops
                store(out, size_t(r) * kCols + size_t(c),
                      {kPoleRadius + kLength * u, kTop - kHeight * (1 - v) - droop, flutter * wave});
            }
        for (int s = 0; s < kPoleSides; ++s) {
            const double a = 2 * kPi * s / kPoleSides;
            const Vec3 rim{kPoleRadius * std::cos(a), 0, kPoleRadius * std::sin(a)};
            store(out, pole + size_t(s), rim);
            store(out, pole + kPoleSides + size_t(s), rim + Vec3{0, kPoleTop, 0});
        }
    }
    return seq;
}

// ---------------------------------------------------------------- tree

// A straight tube's rest vertices: `rings` circles of `sides` vertices from `start` along `dir`.
struct Tube {
    Vec3 start, dir;   // dir: unit axis
    double length, radius_start, radius_end;
    int rings, sides;
};

// A vertex of the tree at rest, and what its motion depends on.
struct TreeVertex {
    Vec3 rest;
    int branch;        // -1 for the trunk
    double along;      // 0 at the branch's base, 1 at its tip
};

void add_tube(const Tube& tube, int branch, std::vector<TreeVertex>& verts, std::vector<uint32_t>& tris) {
    // Two unit vectors perpendicular to the axis.
    const Vec3 helper = std::abs(tube.dir.y) < 0.9 ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
    Vec3 e1{tube.dir.y * helper.z - tube.dir.z * helper.y, tube.dir.z * helper.x - tube.dir.x * helper.z,
            tube.dir.x * helper.y - tube.dir.y * helper.x};
    const double n = std::sqrt(e1.x * e1.x + e1.y * e1.y + e1.z * e1.z);
    e1 = (1 / n) * e1;
    const Vec3 e2{tube.dir.y * e1.z - tube.dir.z * e1.y, tube.dir.z * e1.x - tube.dir.x * e1.z,
                  tube.dir.x * e1.y - tube.dir.y * e1.x};

    const uint32_t first = uint32_t(verts.size());
    for (int r = 0; r < tube.rings; ++r) {
        const double s = r / double(tube.rings - 1);
        const Vec3 center = tube.start + (s * tube.length) * tube.dir;
        const double radius = tube.radius_start + (tube.radius_end - tube.radius_start) * s;
        for (int k = 0; k < tube.sides; ++k) {
            const double a = 2 * kPi * k / tube.sides;
            verts.push_back({center + (radius * std::cos(a)) * e1 + (radius * std::sin(a)) * e2, branch, s});
        }
    }
    for (int r = 0; r + 1 < tube.rings; ++r)
        for (int k = 0; k < tube.sides; ++k) {
            const uint32_t a = first + uint32_t(r * tube.sides + k), b = first + uint32_t(r * tube.sides + (k + 1) % tube.sides);
            add_quad(tris, a, b, b + uint32_t(tube.sides), a + uint32_t(tube.sides));
        }
}

// A trunk with branches bending in a wind that rises from calm: one-shot, the clip ends
// with the tree leaning and swaying, far from its upright first frame.
MeshSequence make_tree(int frames) {
    constexpr double kTrunkHeight = 2.0, kGoldenAngle = 2.399963;
    constexpr int kBranches = 7;
    std::vector<TreeVertex> verts;
    std::vector<uint32_t> tris;
    add_tube({{0, 0, 0}, {0, 1, 0}, kTrunkHeight, 0.09, 0.03, 14, 10}, -1, verts, tris);
    for (int b = 0; b < kBranches; ++b) {
        const double height = 0.6 + 0.2 * b, azimuth = b * kGoldenAngle, elevation = (35 + 2.5 * b) * kPi / 180;
        const Vec3 dir{std::cos(elevation) * std::cos(azimuth), std::sin(elevation), std::cos(elevation) * std::sin(azimuth)};
        add_tube({{0, height, 0}, dir, 0.7 - 0.05 * b, 0.035, 0.01, 7, 6}, b, verts, tris);
    }

    MeshSequence seq = empty_sequence("tree", frames, verts.size());
    seq.triangles = std::move(tris);
    for (int f = 0; f < frames; ++f) {
        const double t = f / double(kFps);
        const double wind = 1 - std::exp(-t / 1.5);   // rises from calm and never returns
        // Top-of-trunk offset: a growing lean plus sway in and across the wind.
        const double bend_x = 0.25 * wind + 0.06 * (0.4 + wind) * std::sin(2 * kPi * 0.55 * t);
        const double bend_z = 0.04 * (0.4 + wind) * std::sin(2 * kPi * 0.37 * t + 1.0);
        float* out = seq.frame(uint32_t(f));
        for (size_t v = 0; v < verts.size(); ++v) {
            const TreeVertex& tv = verts[v];
            // Cantilever bending: offset grows with height squared; the point drops so the
            // trunk keeps its length (the integral of slope^2 / 2).
            const double h = std::max(tv.rest.y, 0.0) / kTrunkHeight;
            const double c2 = (bend_x * bend_x + bend_z * bend_z);
            Vec3 p = tv.rest + Vec3{bend_x * h * h, -(2.0 / 3.0) * c2 * h * h * h / kTrunkHeight, bend_z * h * h};
            if (tv.branch >= 0) {   // branches flutter on their own, more towards the tips
                const double omega = 7.0 + 0.9 * tv.branch, phase = 1.7 * tv.branch;
                const double tip = tv.along * tv.along * (0.3 + wind);
                p = p + Vec3{0.02 * tip * std::sin(1.3 * omega * t + phase), 0.04 * tip * std::sin(omega * t + phase),
                             0.02 * tip * std::cos(1.1 * omega * t + 2 * phase)};
            }
            store(out, v, p);
        }
    }
    return seq;
}

constexpr const char* kNames[] = {"flag", "tree", nullptr};

}  // namespace

MeshSequence make_demo(const std::string& name, int frames) {
    if (name == "flag") return make_flag(frames > 0 ? frames : 120);
    if (name == "tree") return make_tree(frames > 0 ? frames : 90);
    std::string known;
    for (const char* const* n = kNames; *n; ++n) known += std::string(known.empty() ? "" : ", ") + *n;
    throw UsageError("unknown demo '" + name + "' (known: " + known + ")");
}

const char* const* demo_names() { return kNames; }

}  // namespace motex
