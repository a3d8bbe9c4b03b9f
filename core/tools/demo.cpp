#include "core/tools/demo.h"

#include <cmath>
#include <algorithm>

#include "core/format/error.h"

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
    struct Wave {
        double amplitude, wavenumber, omega, skew;
    };
    const Wave waves[] = {
        {1.0, 7.0, 5.3, 0.6}, {0.45, 11.0, 5.3 * std::sqrt(2.0), -1.1}, {0.2, 16.0, 5.3 * 1.618034, 2.3}};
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
    int branch;     // -1 for the trunk
    double along;   // 0 at the branch's base, 1 at its tip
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
            const uint32_t a = first + uint32_t(r * tube.sides + k),
                           b = first + uint32_t(r * tube.sides + (k + 1) % tube.sides);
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
        const Vec3 dir{std::cos(elevation) * std::cos(azimuth), std::sin(elevation),
                       std::cos(elevation) * std::sin(azimuth)};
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
                p = p +
                    Vec3{0.02 * tip * std::sin(1.3 * omega * t + phase), 0.04 * tip * std::sin(omega * t + phase),
                         0.02 * tip * std::cos(1.1 * omega * t + 2 * phase)};
            }
            store(out, v, p);
        }
    }
    return seq;
}

// ---------------------------------------------------------------- one-shots that end elsewhere

// Rotation of p about the unit axis k through the origin by angle a (Rodrigues).
Vec3 rotate(Vec3 p, Vec3 k, double a) {
    const double c = std::cos(a), s = std::sin(a), d = k.x * p.x + k.y * p.y + k.z * p.z;
    const Vec3 cross{k.y * p.z - k.z * p.y, k.z * p.x - k.x * p.z, k.x * p.y - k.y * p.x};
    return c * p + s * cross + (d * (1 - c)) * k;
}
Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

// "collapse": a column that sways, bends over and stays down, the last frames nearly still
// (the end pose is far from the start; only a long way leads back).
MeshSequence make_collapse(int frames) {
    constexpr double kHeight = 2.0;
    std::vector<TreeVertex> verts;
    std::vector<uint32_t> tris;
    add_tube({{0, 0, 0}, {0, 1, 0}, kHeight, 0.22, 0.12, 90, 40}, -1, verts, tris);
    add_tube({{0, 0.9, 0}, {0.8, 0.6, 0}, 0.6, 0.07, 0.04, 25, 16}, 0, verts, tris);
    add_tube({{0, 1.1, 0}, {-0.7, 0.7, 0.1}, 0.55, 0.07, 0.04, 25, 16}, 1, verts, tris);
    MeshSequence seq = empty_sequence("collapse", frames, verts.size());
    seq.triangles = std::move(tris);
    const double T = frames / double(kFps);
    for (int f = 0; f < frames; ++f) {
        const double t = f / double(kFps), u = t / T;
        // A sway travelling up the body that dies out, then a fall between 25 % and 80 % of the
        // clip that comes to rest (the last frames nearly still).
        const double fall = smoothstep(0.25, 0.8, u);
        const double theta = 1.35 * fall;   // total bend angle of the column
        const double twist = 0.4 * fall;
        float* out = seq.frame(uint32_t(f));
        for (size_t v = 0; v < verts.size(); ++v) {
            const TreeVertex& tv = verts[v];
            double limb = 0;
            if (tv.branch >= 0) limb = (0.6 + 0.3 * tv.branch) * fall * tv.along;   // arms fold as it falls
            Vec3 p = tv.rest;
            if (tv.branch >= 0) {
                const Vec3 base{0, tv.branch == 0 ? 0.9 : 1.1, 0};
                p = base + rotate(p - base, {0, 0, 1}, tv.branch == 0 ? limb : -limb);
            }
            // Bend along an arc in the x-y plane: a point at height h on the axis goes to the arc.
            const double h = std::clamp(p.y, 0.0, kHeight), k = theta / kHeight;
            const double a = k * h;
            const Vec3 axis_point =
                std::abs(k) < 1e-9 ? Vec3{0, h, 0} : Vec3{(1 - std::cos(a)) / k, std::sin(a) / k, 0};
            Vec3 off{p.x, p.y - h, p.z};
            off = rotate(rotate(off, {0, 1, 0}, twist * h / kHeight), {0, 0, 1}, -a);
            const double s = h / kHeight, calm = 1 - smoothstep(0.1, 0.5, u);
            const Vec3 sway{0.08 * calm * s * s * std::sin(2 * kPi * 1.1 * t - 2.5 * s), 0,
                            0.05 * calm * s * s * std::sin(2 * kPi * 0.8 * t - 2.0 * s + 1)};
            store(out, v, axis_point + off + sway);
        }
    }
    return seq;
}

// "performer": a figure of ~9k vertices, 175 frames: it dances, pauses almost still, dances
// differently while drifting and turning, and ends elsewhere (like a captured performance).
MeshSequence make_performer(int frames) {
    struct Part {
        Tube tube;
        int joint;
    };   // joint: which angle set moves it
    std::vector<TreeVertex> verts;
    std::vector<uint32_t> tris;
    const Part parts[] = {
        {{{0, 0.9, 0}, {0, 1, 0}, 0.65, 0.17, 0.15, 40, 32}, 0},         // torso
        {{{0, 1.6, 0}, {0, 1, 0}, 0.25, 0.10, 0.02, 16, 24}, 1},         // head
        {{{0.2, 1.45, 0}, {1, -0.2, 0}, 0.3, 0.05, 0.045, 24, 20}, 2},   // upper arms
        {{{-0.2, 1.45, 0}, {-1, -0.2, 0}, 0.3, 0.05, 0.045, 24, 20}, 3},
        {{{0.49, 1.39, 0}, {1, -0.2, 0}, 0.28, 0.04, 0.03, 24, 20}, 4},   // forearms
        {{{-0.49, 1.39, 0}, {-1, -0.2, 0}, 0.28, 0.04, 0.03, 24, 20}, 5},
        {{{0.1, 0.9, 0}, {0, -1, 0}, 0.45, 0.07, 0.055, 30, 20}, 6},   // thighs
        {{{-0.1, 0.9, 0}, {0, -1, 0}, 0.45, 0.07, 0.055, 30, 20}, 7},
        {{{0.1, 0.45, 0}, {0, -1, 0}, 0.43, 0.05, 0.04, 30, 20}, 8},   // shins
        {{{-0.1, 0.45, 0}, {0, -1, 0}, 0.43, 0.05, 0.04, 30, 20}, 9},
    };
    for (const Part& p : parts) add_tube(p.tube, p.joint, verts, tris);
    MeshSequence seq = empty_sequence("performer", frames, verts.size());
    seq.triangles = std::move(tris);
    const double T = frames / double(kFps);
    for (int f = 0; f < frames; ++f) {
        const double t = f / double(kFps), u = t / T;
        // Energy: dance, a near-still pause around 40 %, a second, different dance.
        const double energy = 1 - 0.97 * smoothstep(0.27, 0.37, u) * (1 - smoothstep(0.45, 0.57, u));
        const double style = smoothstep(0.4, 0.7, u);
        auto osc = [&](double w, double ph) { return energy * std::sin(w * t + ph + 1.2 * style); };
        const double sh_r = 0.6 * osc(4.6, 0) + 0.6 * style, sh_l = 0.55 * osc(4.1, 1.3) - 0.5 * style;
        const double el_r = 0.7 + 0.5 * osc(6.3, 0.4), el_l = 0.7 + 0.5 * osc(5.9, 2.0);
        const double hip_r = 0.35 * osc(3.9, 0.2), hip_l = -0.35 * osc(3.9, 0.2) + 0.2 * style;
        const double knee_r = 0.4 + 0.3 * osc(6.4, 1.0), knee_l = 0.4 + 0.3 * osc(6.4, 4.1);
        const double bob = 0.04 * osc(6.4, 0.5), lean = 0.15 * osc(2.6, 0.7) + 0.25 * style;
        const double turn = 1.2 * smoothstep(0.5, 1.0, u);                // slow turn
        const Vec3 drift{0.6 * smoothstep(0.45, 1.0, u), bob, 0.2 * u};   // slow drift
        float* out = seq.frame(uint32_t(f));
        for (size_t v = 0; v < verts.size(); ++v) {
            const TreeVertex& tv = verts[v];
            Vec3 p = tv.rest;
            const int j = tv.branch;
            auto about = [&](Vec3 pivot, Vec3 axis, double a) { p = pivot + rotate(p - pivot, axis, a); };
            if (j == 4) about({0.49, 1.39, 0}, {0, 0, 1}, el_r);
            if (j == 5) about({-0.49, 1.39, 0}, {0, 0, 1}, -el_l);
            if (j == 2 || j == 4) about({0.2, 1.45, 0}, {1, 0, 0}, sh_r);
            if (j == 3 || j == 5) about({-0.2, 1.45, 0}, {1, 0, 0}, sh_l);
            if (j == 8) about({0.1, 0.45, 0}, {1, 0, 0}, knee_r);
            if (j == 9) about({-0.1, 0.45, 0}, {1, 0, 0}, knee_l);
            if (j == 6 || j == 8) about({0.1, 0.9, 0}, {1, 0, 0}, -hip_r);
            if (j == 7 || j == 9) about({-0.1, 0.9, 0}, {1, 0, 0}, -hip_l);
            if (j == 1) about({0, 1.55, 0}, {0, 1, 0}, 0.6 * osc(3.1, 2.2));
            if (j <= 5) about({0, 0.9, 0}, {1, 0, 0}, lean);
            about({0, 0, 0}, {0, 1, 0}, turn);
            store(out, v, p + drift);
        }
    }
    return seq;
}

// "drape": a cloth sheet that falls onto a ball, slides and settles (a simulated cloth's
// one-shot: fast start, slowing ripples, a still end far from the flat start).
MeshSequence make_drape(int frames) {
    constexpr int kN = 64;
    constexpr double kSize = 2.0, kBall = 0.5;
    MeshSequence seq = empty_sequence("drape", frames, size_t(kN) * kN);
    for (int r = 0; r + 1 < kN; ++r)
        for (int c = 0; c + 1 < kN; ++c) {
            const uint32_t a = uint32_t(r * kN + c);
            add_quad(seq.triangles, a, a + 1, a + 1 + kN, a + kN);
        }
    const double T = frames / double(kFps);
    for (int f = 0; f < frames; ++f) {
        const double t = f / double(kFps), u = t / T;
        const double drop = 1.2 * smoothstep(0.0, 0.35, u);    // the sheet comes down on the ball
        const double slide = 0.25 * smoothstep(0.3, 0.9, u);   // and slides off to one side
        float* out = seq.frame(uint32_t(f));
        for (int r = 0; r < kN; ++r)
            for (int c = 0; c < kN; ++c) {
                const double x0 = kSize * (c / double(kN - 1) - 0.5), z0 = kSize * (r / double(kN - 1) - 0.5);
                const double rho = std::sqrt(x0 * x0 + z0 * z0);
                // Rest height over the ball: on it inside, hanging outside (outer cloth drops more).
                const double on = rho < kBall ? std::sqrt(kBall * kBall - rho * rho) : 0.0;
                const double hang = rho < kBall ? 0.0 : -0.9 * (rho - kBall);
                const double contact = smoothstep(0.15 + 0.25 * rho, 0.45 + 0.3 * rho, u);
                const double ripple = 0.04 * contact * std::exp(-4 * u) * std::sin(9 * rho - 14 * t);
                const double y = 1.5 - drop + (on + hang - (1.5 - 1.2)) * contact + ripple;
                const double pull = 1 - 0.25 * contact * std::min(1.0, std::max(0.0, rho - kBall));   // drapes inward
                store(out, size_t(r) * kN + size_t(c), {x0 * pull + slide, y, z0 * pull});
            }
    }
    return seq;
}

constexpr const char* kNames[] = {"flag", "tree", "collapse", "performer", "drape", nullptr};

}   // namespace

MeshSequence make_demo(const std::string& name, int frames) {
    if (name == "flag") return make_flag(frames > 0 ? frames : 120);
    if (name == "tree") return make_tree(frames > 0 ? frames : 90);
    if (name == "collapse") return make_collapse(frames > 0 ? frames : 53);
    if (name == "performer") return make_performer(frames > 0 ? frames : 175);
    if (name == "drape") return make_drape(frames > 0 ? frames : 90);
    std::string known;
    for (const char* const* n = kNames; *n; ++n) known += std::string(known.empty() ? "" : ", ") + *n;
    throw UsageError("unknown demo '" + name + "' (known: " + known + ")");
}

const char* const* demo_names() { return kNames; }

}   // namespace motex
