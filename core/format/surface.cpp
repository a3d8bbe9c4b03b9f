#include "core/format/surface.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace motex {

namespace {

using nlohmann::json;

// A non-negative integer, whether parsed (unsigned) or built in memory (signed).
bool is_count(const json& v) { return v.is_number_integer() && (v.is_number_unsigned() || v.get<int64_t>() >= 0); }

// Checks of one JSON object: every key known, every value of its type and range. The first
// problem is kept (with its path); later checks then do nothing.
struct Check {
    std::string problem;

    bool fail(const std::string& path, const std::string& why) {
        if (problem.empty()) problem = path + " " + why;
        return false;
    }
    bool object(const json& o, const std::string& path, std::initializer_list<const char*> keys) {
        if (!o.is_object()) return fail(path, "must be an object");
        for (auto it = o.begin(); it != o.end(); ++it) {
            bool known = false;
            for (const char* k : keys) known = known || it.key() == k;
            if (!known) return fail(path + "." + it.key(), "is not allowed");
        }
        return true;
    }
    bool number(const json& o, const char* key, const std::string& path, double lo, double hi) {
        auto it = o.find(key);
        if (it == o.end()) return true;
        const std::string p = path + "." + key;
        if (!it->is_number() || !std::isfinite(it->get<double>())) return fail(p, "must be a finite number");
        if (it->get<double>() < lo || it->get<double>() > hi)
            return fail(p, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return true;
    }
    bool numbers(const json& o, const char* key, const std::string& path, size_t n) {
        auto it = o.find(key);
        if (it == o.end()) return true;
        const std::string p = path + "." + key;
        if (!it->is_array() || it->size() != n) return fail(p, "must be an array of " + std::to_string(n) + " numbers");
        for (size_t i = 0; i < n; ++i) {
            const json& v = (*it)[i];
            if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0 || v.get<double>() > 1)
                return fail(p + "[" + std::to_string(i) + "]", "must be a number in [0, 1]");
        }
        return true;
    }
    // An optional unsigned index < n.
    bool index(const json& o, const char* key, const std::string& path, size_t n, bool required = false) {
        auto it = o.find(key);
        if (it == o.end()) return required ? fail(path + "." + key, "is missing") : true;
        if (!is_count(*it) || it->get<uint64_t>() >= n)
            return fail(path + "." + key, "must be an index below " + std::to_string(n));
        return true;
    }
    bool one_of(const json& o, const char* key, const std::string& path, std::initializer_list<int> values) {
        auto it = o.find(key);
        if (it == o.end()) return true;
        if (is_count(*it))
            for (int v : values)
                if (it->get<uint64_t>() == uint64_t(v)) return true;
        return fail(path + "." + key, "is not a glTF sampler value");
    }
    void texture_ref(const json& m, const char* key, const std::string& path, size_t textures,
                     const char* extra = nullptr) {
        auto it = m.find(key);
        if (it == m.end()) return;
        const std::string p = path + "." + key;
        if (extra ? !object(*it, p, {"index", extra}) : !object(*it, p, {"index"})) return;
        index(*it, "index", p, textures, true);
        if (extra && std::strcmp(extra, "strength") == 0) number(*it, extra, p, 0, 1);
        if (extra && std::strcmp(extra, "scale") == 0) number(*it, extra, p, -1e6, 1e6);
    }
    bool array(const json& doc, const char* key, size_t max) {
        auto it = doc.find(key);
        if (it == doc.end()) return fail(key, "is missing");
        if (!it->is_array()) return fail(key, "must be an array");
        if (it->size() > max) return fail(key, "has more than " + std::to_string(max) + " entries");
        return true;
    }
};

}   // namespace

std::string image_mime_type(std::span<const uint8_t> b) {
    static constexpr uint8_t png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (b.size() >= 8 && std::memcmp(b.data(), png, 8) == 0) return "image/png";
    if (b.size() >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff) return "image/jpeg";
    return "";
}

std::string material_problem(const json& doc, std::span<const std::span<const uint8_t>> images) {
    Check c;
    if (!c.object(doc, "MATL", {"material", "textures", "samplers", "images"})) return c.problem;
    if (!c.array(doc, "textures", kMaxMaterialTextures) || !c.array(doc, "samplers", kMaxMaterialSamplers) ||
        !c.array(doc, "images", kMaxMaterialImages))
        return c.problem;
    const json &textures = doc["textures"], &samplers = doc["samplers"], &imgs = doc["images"];
    if (imgs.size() != images.size())
        return "MATL names " + std::to_string(imgs.size()) + " images, MIMG holds " + std::to_string(images.size());
    uint64_t total = 0;
    for (size_t i = 0; i < imgs.size(); ++i) {
        const std::string p = "images[" + std::to_string(i) + "]";
        if (!c.object(imgs[i], p, {"mimeType", "byteLength"})) return c.problem;
        const auto mime = imgs[i].find("mimeType");
        const auto length = imgs[i].find("byteLength");
        if (mime == imgs[i].end() || !mime->is_string()) return p + ".mimeType must be a string";
        if (length == imgs[i].end() || !is_count(*length) || length->get<uint64_t>() != images[i].size())
            return p + ".byteLength must be the image's size, " + std::to_string(images[i].size());
        const std::string actual = image_mime_type(images[i]);
        if (actual.empty()) return p + " is neither PNG nor JPEG (by its first bytes)";
        if (*mime != actual) return p + ".mimeType is " + mime->get<std::string>() + " but the bytes are " + actual;
        total += images[i].size();
    }
    if (total > kMaxMaterialImageBytes)
        return "images are " + std::to_string(total) + " bytes, over the limit of " +
            std::to_string(kMaxMaterialImageBytes);
    for (size_t i = 0; i < samplers.size(); ++i) {
        const std::string p = "samplers[" + std::to_string(i) + "]";
        const json& s = samplers[i];
        if (c.object(s, p, {"magFilter", "minFilter", "wrapS", "wrapT"}) && c.one_of(s, "magFilter", p, {9728, 9729}) &&
            c.one_of(s, "minFilter", p, {9728, 9729, 9984, 9985, 9986, 9987}) &&
            c.one_of(s, "wrapS", p, {33071, 33648, 10497}))
            c.one_of(s, "wrapT", p, {33071, 33648, 10497});
    }
    for (size_t i = 0; i < textures.size() && c.problem.empty(); ++i) {
        const std::string p = "textures[" + std::to_string(i) + "]";
        if (c.object(textures[i], p, {"source", "sampler"}) && c.index(textures[i], "source", p, imgs.size(), true))
            c.index(textures[i], "sampler", p, samplers.size());
    }
    if (!c.problem.empty()) return c.problem;

    const auto m = doc.find("material");
    if (m == doc.end()) return "material is missing";
    const size_t T = textures.size();
    if (!c.object(*m, "material",
                  {"name", "pbrMetallicRoughness", "normalTexture", "occlusionTexture", "emissiveTexture",
                   "emissiveFactor", "alphaMode", "alphaCutoff", "doubleSided"}))
        return c.problem;
    if (auto n = m->find("name"); n != m->end() && (!n->is_string() || n->get<std::string>().size() > 256))
        return "material.name must be a string of at most 256 bytes";
    if (auto pbr = m->find("pbrMetallicRoughness"); pbr != m->end()) {
        const std::string p = "material.pbrMetallicRoughness";
        if (c.object(*pbr, p,
                     {"baseColorFactor", "metallicFactor", "roughnessFactor", "baseColorTexture",
                      "metallicRoughnessTexture"}) &&
            c.numbers(*pbr, "baseColorFactor", p, 4) && c.number(*pbr, "metallicFactor", p, 0, 1) &&
            c.number(*pbr, "roughnessFactor", p, 0, 1)) {
            c.texture_ref(*pbr, "baseColorTexture", p, T);
            c.texture_ref(*pbr, "metallicRoughnessTexture", p, T);
        }
    }
    c.texture_ref(*m, "normalTexture", "material", T, "scale");
    c.texture_ref(*m, "occlusionTexture", "material", T, "strength");
    c.texture_ref(*m, "emissiveTexture", "material", T);
    c.numbers(*m, "emissiveFactor", "material", 3);
    c.number(*m, "alphaCutoff", "material", 0, 1e6);
    if (auto a = m->find("alphaMode");
        a != m->end() && !(a->is_string() && (*a == "OPAQUE" || *a == "MASK" || *a == "BLEND")))
        c.fail("material.alphaMode", "must be OPAQUE, MASK or BLEND");
    if (auto d = m->find("doubleSided"); d != m->end() && !d->is_boolean())
        c.fail("material.doubleSided", "must be true or false");
    return c.problem;
}

json parse_material_json(std::string_view text) {
    if (text.size() > kMaxMaterialJsonBytes)
        throw std::runtime_error("MATL is " + std::to_string(text.size()) + " bytes, over the limit of " +
                                 std::to_string(kMaxMaterialJsonBytes));
    bool too_deep = false;
    // The callback sees each value with its depth; returning false discards it, and the flag
    // then rejects the document (a deep one is never a valid material).
    const json::parser_callback_t depth = [&](int d, json::parse_event_t, json&) {
        if (d > 6) too_deep = true;
        return !too_deep;
    };
    json doc;
    try {
        doc = json::parse(text.begin(), text.end(), depth);
    } catch (const json::exception& e) {
        throw std::runtime_error(std::string("MATL is not valid JSON: ") + e.what());
    }
    if (too_deep) throw std::runtime_error("MATL nests deeper than 6 levels");
    return doc;
}

std::string texcoord_problem(std::span<const float> uv) {
    for (size_t i = 0; i < uv.size(); ++i)
        if (!(std::fabs(uv[i]) <= kMaxTexcoord))
            return "texture coordinate " + std::to_string(uv[i]) + " of vertex " + std::to_string(i / 2) +
                " is not a finite number within +-1e6";
    return "";
}

}   // namespace motex
