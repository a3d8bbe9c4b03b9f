// The GLB's normals (core/io/gltf_weights_writer.h): int8 normal targets (KHR_mesh_quantization)
// with a power-of-two scale folded into the weights, against the float layout they replace. Both
// files are decoded here from their bytes, as a renderer does: normal(k) = NORMAL + sum of key
// k's weights x the normal targets, then normalized (three.js does it in the shader).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "core/io/gltf_weights_writer.h"
#include "core/io/load_animation.h"
#include "core/runtime/frame_terms.h"
#include "core/runtime/motion_texture.h"
#include "core/runtime/player.h"
#include "tests/test_support.h"

using namespace motex;

namespace {

// A GLB's JSON and BIN, and its accessors read as floats (float or normalized int8, any stride).
struct Glb {
    nlohmann::json json;
    std::vector<uint8_t> bin;

    explicit Glb(const std::vector<uint8_t>& b) {
        uint32_t jl = 0, bl = 0;
        std::memcpy(&jl, b.data() + 12, 4);
        json = nlohmann::json::parse(b.begin() + 20, b.begin() + 20 + jl);
        std::memcpy(&bl, b.data() + 20 + jl, 4);
        bin.assign(b.begin() + 28 + jl, b.begin() + 28 + jl + bl);
    }
    std::vector<float> floats(size_t index) const {
        const auto& a = json["accessors"][index];
        const size_t count = a["count"], width = a["type"] == "VEC3" ? 3 : 1;
        std::vector<float> out(count * width, 0.0f);
        const int type = a["componentType"];
        const size_t size = type == 5126 ? 4 : 1;
        REQUIRE((type == 5126 || (type == 5120 && a.value("normalized", false))));
        if (a.contains("bufferView")) {
            const auto& v = json["bufferViews"][size_t(a["bufferView"])];
            const size_t at = size_t(v.value("byteOffset", 0)) + size_t(a.value("byteOffset", 0));
            const size_t stride = v.value("byteStride", width * size);
            for (size_t e = 0; e < count; ++e)
                for (size_t c = 0; c < width; ++c) {
                    const uint8_t* p = bin.data() + at + e * stride + c * size;
                    if (type == 5126)
                        std::memcpy(&out[e * width + c], p, 4);
                    else
                        out[e * width + c] = std::max(float(int8_t(*p)) / 127.0f, -1.0f);
                }
        }
        if (a.contains("sparse")) {   // u32 indices, float values (what the writer makes)
            const auto& s = a["sparse"];
            const auto& iv = json["bufferViews"][size_t(s["indices"]["bufferView"])];
            const auto& vv = json["bufferViews"][size_t(s["values"]["bufferView"])];
            for (size_t i = 0; i < size_t(s["count"]); ++i) {
                uint32_t k;
                std::memcpy(&k, bin.data() + size_t(iv["byteOffset"]) + 4 * i, 4);
                std::memcpy(&out[k], bin.data() + size_t(vv["byteOffset"]) + 4 * i, 4);
            }
        }
        return out;
    }
};

// A key's normals as a renderer computes them: base NORMAL + sum of the key's weights x the
// normal targets (decoded once), per vertex normalized; `length` is the sum's length.
struct KeyNormals {
    std::vector<float> base, weights;
    std::vector<std::vector<float>> targets;

    explicit KeyNormals(const Glb& g) {
        const auto& prim = g.json["meshes"][0]["primitives"][0];
        base = g.floats(prim["attributes"]["NORMAL"]);
        for (const auto& t : prim["targets"]) targets.push_back(g.floats(t["NORMAL"]));
        weights = g.floats(g.json["animations"][0]["samplers"][0]["output"]);
    }
    void at(size_t k, std::vector<double>& n, std::vector<double>& length) const {
        n.assign(base.begin(), base.end());
        for (size_t t = 0; t < targets.size(); ++t)
            if (const double x = weights[k * targets.size() + t]; x != 0)
                for (size_t i = 0; i < n.size(); ++i) n[i] += x * targets[t][i];
        normalize(n, length);
    }
    static void normalize(std::vector<double>& n, std::vector<double>& length) {
        length.resize(n.size() / 3);
        for (size_t v = 0; v < length.size(); ++v) {
            double* m = &n[3 * v];
            length[v] = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
            for (size_t c = 0; c < 3; ++c) m[c] /= std::max(length[v], 1e-30);
        }
    }
};

// The shape's own normals (area-weighted face normals, as the writer computes them per source
// frame) of one played frame.
void shape_normals(const float* p, size_t V, std::span<const uint32_t> tris, std::vector<double>& n) {
    n.assign(3 * V, 0.0);
    for (size_t t = 0; t + 2 < tris.size(); t += 3) {
        const float *a = p + 3 * size_t(tris[t]), *b = p + 3 * size_t(tris[t + 1]), *c = p + 3 * size_t(tris[t + 2]);
        const double e1[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
        const double e2[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
        const double f[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                             e1[0] * e2[1] - e1[1] * e2[0]};
        for (size_t j = 0; j < 3; ++j)
            for (size_t k = 0; k < 3; ++k) n[3 * size_t(tris[t + j]) + k] += f[k];
    }
    std::vector<double> length;
    KeyNormals::normalize(n, length);
}

// Angles in degrees between unit normals, as a histogram of 0.01-degree bins (percentiles
// without keeping millions of values).
struct Angles {
    std::vector<uint64_t> bins = std::vector<uint64_t>(18001, 0);
    uint64_t count = 0;
    double max = 0;
    void add(const double* a, const double* b) {
        const double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        const double deg = std::acos(std::clamp(dot, -1.0, 1.0)) * 180.0 / M_PI;
        ++bins[size_t(deg * 100)];
        ++count;
        max = std::max(max, deg);
    }
    double percentile(double q) const {   // upper edge of the bin holding the q-th value
        uint64_t seen = 0;
        for (size_t i = 0; i < bins.size(); ++i)
            if ((seen += bins[i]) >= uint64_t(std::ceil(q * double(count)))) return double(i + 1) / 100;
        return max;
    }
};

std::vector<FrameTerms> played_terms(const std::shared_ptr<const MotionTexture>& tex, size_t n, uint64_t seed) {
    Player player(tex, std::make_shared<MorphCache>(), seed);
    player.set_frame_data(false);
    std::vector<FrameTerms> terms;
    for (size_t k = 0; k < n; ++k) terms.push_back(player.next().terms);
    return terms;
}

// The clips the test measures: the demos, and the shared ones when present.
std::vector<std::pair<std::string, std::shared_ptr<const MotionTexture>>> clips() {
    std::vector<std::pair<std::string, std::shared_ptr<const MotionTexture>>> out = {
        {"flag", test::demo_texture("flag")}, {"tree", test::demo_texture("tree")}};
    for (const char* clip : {"pdance", "horse-gallop"})
        if (const auto dir = test::shared_data(clip))
            out.emplace_back(clip,
                             MotionTexture::from_bytes(test::shared_mtex_bytes(*dir), std::string(clip) + ".mtex"));
    return out;
}

}   // namespace

TEST_CASE(
    "int8 normal targets: 99% within 1.5 degrees of the float layout's normals (pdance 6), as near the shape's own",
    "[gltf_weights][normals]") {
    for (const auto& [name, tex] : clips()) {
        INFO(name);
        const size_t n = 2000, V = tex->vertex_count();
        const std::vector<FrameTerms> terms = played_terms(tex, n, 1);
        GlbOptions as_float;
        as_float.float_normals = true;
        const Glb q(weights_glb(*tex, terms)), f(weights_glb(*tex, terms, as_float));
        CHECK(q.json["extensionsRequired"] == nlohmann::json::array({"KHR_mesh_quantization"}));
        CHECK(!f.json.contains("extensionsRequired"));
        const KeyNormals qk(q), fk(f);
        REQUIRE(qk.weights.size() == n * qk.targets.size());
        // Where the float sum is short (a spline's tangent terms cancel: a normal turning fast
        // between source frames) its direction is noise in both layouts: compared where >= 0.5.
        Angles to_float, q_truth, f_truth;
        size_t short_sums = 0;
        std::vector<double> qn, fn, truth, ql, fl;
        Player player(tex, std::make_shared<MorphCache>(), 1);
        for (size_t k = 0; k < n; ++k) {
            qk.at(k, qn, ql);
            fk.at(k, fn, fl);
            shape_normals(player.next().positions, V, tex->triangles(), truth);
            for (size_t v = 0; v < V; ++v) {
                if (fl[v] >= 0.5) to_float.add(&qn[3 * v], &fn[3 * v]);
                short_sums += fl[v] < 0.5;
                q_truth.add(&qn[3 * v], &truth[3 * v]);
                f_truth.add(&fn[3 * v], &truth[3 * v]);
            }
        }
        WARN(name << ", " << n << " keys x " << V << " vertices: int8 vs float normals (float sum >= 0.5, "
                  << to_float.count << " of " << n * V << "): max " << to_float.max
                  << " deg, 99% <= " << to_float.percentile(0.99) << ", 99.9% <= " << to_float.percentile(0.999)
                  << "; to the shape's normals: int8 99% <= " << q_truth.percentile(0.99)
                  << ", 99.9% <= " << q_truth.percentile(0.999) << " deg, float 99% <= " << f_truth.percentile(0.99)
                  << ", 99.9% <= " << f_truth.percentile(0.999));
        // Under 5%: pdance 4.5% since issue 9's third pass (0.9% before), whose ways back are longer
        // splines between more distant poses; flag, tree and horse-gallop stay near 0.
        CHECK(short_sums * 20 <= n * V);
        // pdance's splines have |weights| summing to up to 14, which multiplies int8's steps.
        CHECK(to_float.percentile(0.99) <= (name == "pdance" ? 6.0 : 1.5));
        // Quantization adds little to what blending normals costs.
        CHECK(q_truth.percentile(0.99) <= f_truth.percentile(0.99) + 0.5);
        CHECK(q_truth.percentile(0.999) <= f_truth.percentile(0.999) + 1.0);
    }
}

TEST_CASE("int8 normal targets keep the positions exact: weight x s_t times target / s_t", "[gltf_weights][normals]") {
    auto tex = test::demo_texture("flag");
    const std::vector<FrameTerms> terms = played_terms(tex, 600, 2);
    GlbOptions as_float, none;
    as_float.float_normals = true;
    none.normals = false;
    const Glb q(weights_glb(*tex, terms)), f(weights_glb(*tex, terms, as_float)), p(weights_glb(*tex, terms, none));
    const auto& scales = q.json["asset"]["extras"]["motex"]["target_scales"];
    const size_t targets = tex->frame_count() - 1;
    REQUIRE(scales.size() == targets);
    bool some_not_one = false;
    for (const auto& s : scales) {
        int e = 0;
        CHECK(std::frexp(float(s), &e) == 0.5f);   // a power of two
        CHECK(float(s) <= 2.0f);
        some_not_one = some_not_one || float(s) != 1.0f;
    }
    CHECK(some_not_one);   // the test exercises scaling
    CHECK(!p.json["asset"]["extras"]["motex"].contains("target_scales"));
    // Every target's weight x displacement is the same float in every layout, per key and vertex.
    const auto& qp = q.json["meshes"][0]["primitives"][0]["targets"];
    const auto& fp = f.json["meshes"][0]["primitives"][0]["targets"];
    const std::vector<float> qw = q.floats(q.json["animations"][0]["samplers"][0]["output"]);
    const std::vector<float> fw = f.floats(f.json["animations"][0]["samplers"][0]["output"]);
    size_t products = 0, differ = 0, weights_differ = 0;
    for (size_t t = 0; t < targets; ++t) {
        const std::vector<float> qd = q.floats(qp[t]["POSITION"]), fd = f.floats(fp[t]["POSITION"]);
        for (size_t k = 0; k < terms.size(); ++k) {
            const float a = qw[k * targets + t], b = fw[k * targets + t];
            if (b == 0) continue;
            weights_differ += a != b * float(scales[t]);
            for (size_t i = 0; i < qd.size(); ++i) ++products, differ += a * qd[i] != b * fd[i];
        }
    }
    CHECK(products > 0);
    CHECK(weights_differ == 0);
    CHECK(differ == 0);
    // A third of the float normals' bytes: 4 bytes per vertex and target instead of 12.
    const double normal_bytes = double(targets) * tex->vertex_count();
    CHECK(double(f.bin.size() - q.bin.size()) == Approx(8 * normal_bytes).epsilon(0.01));
}
