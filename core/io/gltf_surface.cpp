#include "core/io/gltf_surface.h"

#include <filesystem>
#include <map>

#include "core/format/error.h"

namespace motex {

namespace {

using nlohmann::json;

std::string at(const char* array, uint64_t i) { return std::string(array) + "[" + std::to_string(i) + "]"; }

// base64 (RFC 4648, padding optional); nullopt-like failure as false.
bool base64_decode(std::string_view in, std::vector<uint8_t>& out) {
    uint32_t acc = 0;
    int bits = 0;
    for (char ch : in) {
        int v;
        if (ch >= 'A' && ch <= 'Z')
            v = ch - 'A';
        else if (ch >= 'a' && ch <= 'z')
            v = ch - 'a' + 26;
        else if (ch >= '0' && ch <= '9')
            v = ch - '0' + 52;
        else if (ch == '+' || ch == '-')
            v = 62;
        else if (ch == '/' || ch == '_')
            v = 63;
        else if (ch == '=')
            break;
        else
            return false;
        acc = (acc << 6) | uint32_t(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(uint8_t(acc >> bits));
        }
    }
    return true;
}

// Reads the images, textures and samplers the material refers to, renumbered in the order met.
struct Reader {
    const json& top;
    bool has_uv0;
    const std::string& file;
    FolderAccess& access;
    const GltfViewBytes& view;
    uint64_t budget;   // image bytes still allowed
    SurfaceMaterial out;
    std::map<uint64_t, size_t> textures, images, samplers;   // source index -> ours

    [[noreturn]] void fail(const std::string& where, const std::string& why) const {
        throw InputError(file, where, why);
    }
    const json& element(const char* array, uint64_t i, const std::string& from) const {
        auto a = top.find(array);
        if (a == top.end() || !a->is_array() || i >= a->size())
            fail(from, std::string("refers to ") + at(array, i) + ", which does not exist");
        if (!(*a)[i].is_object()) fail(at(array, i), "is not an object");
        return (*a)[i];
    }

    std::vector<uint8_t> image_bytes(const json& img, const std::string& where) {
        std::vector<uint8_t> bytes;
        if (auto bv = img.find("bufferView"); bv != img.end()) {
            if (!bv->is_number_unsigned() || bv->get<uint64_t>() > uint64_t(INT32_MAX))
                fail(where, "bufferView must be an index");
            const std::span<const uint8_t> b = view(bv->get<int>(), where);
            if (b.size() > budget) fail(where, too_large(b.size()));
            bytes.assign(b.begin(), b.end());
        } else if (auto u = img.find("uri"); u != img.end() && u->is_string()) {
            const std::string& uri = u->get_ref<const std::string&>();
            if (uri.rfind("data:", 0) == 0) {
                const size_t comma = uri.find(',');
                const std::string head = uri.substr(0, comma);   // data:<type>;base64
                if (comma == std::string::npos || head.size() < 7 || head.compare(head.size() - 7, 7, ";base64") != 0)
                    fail(where, "a data: uri must be base64 (data:<type>;base64,...)");
                if ((uri.size() - comma) / 4 * 3 > budget) fail(where, too_large((uri.size() - comma) / 4 * 3));
                if (!base64_decode(std::string_view(uri).substr(comma + 1), bytes))
                    fail(where, "the data: uri is not valid base64");
            } else {
                bytes = external(uri_decode(uri), where);
            }
        } else {
            fail(where, "has neither a bufferView nor a uri");
        }
        if (image_mime_type(bytes).empty()) fail(where, "is neither PNG nor JPEG (by its first bytes)");
        budget -= bytes.size();
        return bytes;
    }

    // A file next to the glTF, through the same checks as its buffers (gltf_files.h).
    std::vector<uint8_t> external(const std::string& uri, const std::string& where) {
        if (access.root.empty()) fail(where, "an image uri names a file, but this glTF may read none (use data: URIs)");
        const std::string path = access.root + "/" + uri;
        access.refused.clear();
        if (!folder_file_exists(path, &access)) {
            if (!access.refused.empty())   // nothing about the file named: it may be anywhere
                fail(where,
                     "an image uri names a file outside the glTF's folder (only files next to the glTF, or "
                     "data: URIs, are read)");
            fail(where, "image file " + uri + " does not exist next to the glTF");
        }
        std::error_code ec;
        const uint64_t size = std::filesystem::file_size(path, ec);
        if (ec || size > budget) fail(where, ec ? "cannot read the image file" : too_large(size));
        std::vector<unsigned char> data;
        std::string err;
        if (!folder_read(&data, &err, path, &access)) fail(where, "cannot read the image file: " + err);
        return {data.begin(), data.end()};
    }

    std::string too_large(uint64_t size) const {
        return "the material's images are over the limit of " + std::to_string(budget + out_bytes()) +
            " bytes (this one is " + std::to_string(size) + ")";
    }
    uint64_t out_bytes() const {
        uint64_t n = 0;
        for (const auto& i : out.images) n += i.size();
        return n;
    }

    size_t image(uint64_t i, const std::string& from) {
        if (auto it = images.find(i); it != images.end()) return it->second;
        const json& img = element("images", i, from);
        std::vector<uint8_t> bytes = image_bytes(img, at("images", i));
        out.doc["images"].push_back({{"mimeType", image_mime_type(bytes)}, {"byteLength", bytes.size()}});
        out.images.push_back(std::move(bytes));
        return images[i] = out.images.size() - 1;
    }

    size_t sampler(uint64_t i, const std::string& from) {
        if (auto it = samplers.find(i); it != samplers.end()) return it->second;
        const json& s = element("samplers", i, from);
        json ours = json::object();
        for (const char* k : {"magFilter", "minFilter", "wrapS", "wrapT"})
            if (s.contains(k)) ours[k] = s[k];
        out.doc["samplers"].push_back(std::move(ours));
        return samplers[i] = out.doc["samplers"].size() - 1;
    }

    // A textureInfo as ours ({"index": our texture} + `extra`), or null when left out.
    json texture_ref(const json& info, const std::string& where, const char* extra = nullptr) {
        if (!info.is_object()) fail(where, "must be an object");
        const auto idx = info.find("index");
        if (idx == info.end() || !idx->is_number_unsigned()) fail(where, "index must be a texture index");
        const auto tc = info.find("texCoord");
        if (!has_uv0 || (tc != info.end() && !(tc->is_number_unsigned() && tc->get<uint64_t>() == 0))) return nullptr;
        const uint64_t t = idx->get<uint64_t>();
        auto known = textures.find(t);
        if (known == textures.end()) {
            const json& tex = element("textures", t, where);
            const auto source = tex.find("source");
            if (source == tex.end()) return nullptr;   // only an extension's image (KTX2, WebP): not carried
            if (!source->is_number_unsigned()) fail(at("textures", t), "source must be an image index");
            json ours = {{"source", image(source->get<uint64_t>(), at("textures", t))}};
            if (auto s = tex.find("sampler"); s != tex.end()) {
                if (!s->is_number_unsigned()) fail(at("textures", t), "sampler must be a sampler index");
                ours["sampler"] = sampler(s->get<uint64_t>(), at("textures", t));
            }
            out.doc["textures"].push_back(std::move(ours));
            known = textures.emplace(t, out.doc["textures"].size() - 1).first;
        }
        json ref = {{"index", known->second}};
        if (extra && info.contains(extra)) ref[extra] = info[extra];
        return ref;
    }
};

}   // namespace

std::string uri_decode(const std::string& uri) {
    std::string s;
    for (size_t i = 0; i < uri.size(); ++i) {
        const auto hex = [](char c) {
            return c >= '0' && c <= '9' ? c - '0'
                : c >= 'a' && c <= 'f'  ? c - 'a' + 10
                : c >= 'A' && c <= 'F'  ? c - 'A' + 10
                                        : -1;
        };
        if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
            s.push_back(char(hex(uri[i + 1]) * 16 + hex(uri[i + 2])));
            i += 2;
        } else {
            s.push_back(uri[i]);
        }
    }
    return s;
}

SurfaceMaterial read_gltf_material(const json& top, int index, bool has_uv0, const std::string& file,
                                   FolderAccess& access, const GltfViewBytes& view, uint64_t max_image_bytes) {
    Reader r{top, has_uv0, file, access, view, std::min(max_image_bytes, kMaxMaterialImageBytes), {}, {}, {}, {}};
    r.out.doc = {{"material", json::object()},
                 {"textures", json::array()},
                 {"samplers", json::array()},
                 {"images", json::array()}};
    const std::string where = at("materials", uint64_t(index));
    const json& m = r.element("materials", uint64_t(index), "the primitive's material");
    json& ours = r.out.doc["material"];
    if (auto n = m.find("name"); n != m.end() && n->is_string() && n->get_ref<const std::string&>().size() <= 256)
        ours["name"] = *n;
    for (const char* k : {"emissiveFactor", "alphaMode", "alphaCutoff", "doubleSided"})
        if (m.contains(k)) ours[k] = m[k];
    const auto slot = [&](const json& from, json& to, const char* key, const std::string& path,
                          const char* extra = nullptr) {
        if (!from.contains(key)) return;
        json ref = r.texture_ref(from[key], path + "." + key, extra);
        if (!ref.is_null()) to[key] = std::move(ref);
    };
    if (auto pbr = m.find("pbrMetallicRoughness"); pbr != m.end()) {
        const std::string p = where + ".pbrMetallicRoughness";
        if (!pbr->is_object()) r.fail(p, "must be an object");
        json& to = ours["pbrMetallicRoughness"] = json::object();
        for (const char* k : {"baseColorFactor", "metallicFactor", "roughnessFactor"})
            if (pbr->contains(k)) to[k] = (*pbr)[k];
        slot(*pbr, to, "baseColorTexture", p);
        slot(*pbr, to, "metallicRoughnessTexture", p);
    }
    slot(m, ours, "normalTexture", where, "scale");
    slot(m, ours, "occlusionTexture", where, "strength");
    slot(m, ours, "emissiveTexture", where);
    if (const std::string e = material_problem(r.out.doc, r.out.image_spans()); !e.empty()) r.fail(where, e);
    return std::move(r.out);
}

}   // namespace motex
