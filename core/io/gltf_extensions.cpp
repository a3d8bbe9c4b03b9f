#include "core/io/gltf_extensions.h"

#include <cstring>
#include <vector>

#include "core/format/error.h"

namespace motex {

nlohmann::json gltf_top_level_json(std::span<const uint8_t> bytes, bool glb) {
    auto u32 = [&](size_t at) {
        uint32_t v;
        std::memcpy(&v, bytes.data() + at, 4);
        return v;
    };
    if (!glb) return nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
    if (bytes.size() < 20 || u32(16) != 0x4E4F534Au) return nullptr;   // chunk 0 must be "JSON"
    const size_t length = u32(12);
    if (length > bytes.size() - 20) return nullptr;
    return nlohmann::json::parse(bytes.begin() + 20, bytes.begin() + 20 + std::ptrdiff_t(length), nullptr, false);
}

namespace {

std::vector<std::string> extension_names(const nlohmann::json& top, const char* key) {
    std::vector<std::string> v;
    if (!top.is_object() || !top.contains(key) || !top[key].is_array()) return v;
    for (const auto& e : top[key])
        if (e.is_string()) v.push_back(e.get<std::string>());
    return v;
}

std::string indexed(const char* array, size_t i) { return std::string(array) + "[" + std::to_string(i) + "]"; }

}   // namespace

bool supported_gltf_extension(const std::string& name) { return name == "KHR_mesh_quantization"; }

void check_gltf_extensions(const nlohmann::json& top, const std::string& file) {
    for (const std::string& ext : extension_names(top, "extensionsRequired"))
        if (!supported_gltf_extension(ext))
            throw InputError(file, "extensionsRequired",
                             "unsupported required extension " + ext +
                                 " (motex reads uncompressed glTF, with or without KHR_mesh_quantization: export it "
                                 "without mesh compression)");
    // An EXT_meshopt_compression fallback buffer without a uri holds no bytes even when the
    // extension is only "used": the loader would read the GLB's BIN (compressed data) in its
    // place, silently wrong positions.
    if (top.is_object() && top.contains("buffers") && top["buffers"].is_array())
        for (size_t i = 0; i < top["buffers"].size(); ++i) {
            const auto& b = top["buffers"][i];
            if (!b.is_object() || b.contains("uri")) continue;
            const auto* fallback = b.contains("extensions") && b["extensions"].is_object() &&
                    b["extensions"].contains("EXT_meshopt_compression") &&
                    b["extensions"]["EXT_meshopt_compression"].is_object()
                ? &b["extensions"]["EXT_meshopt_compression"]
                : nullptr;
            if (fallback && fallback->contains("fallback") && (*fallback)["fallback"] == true)
                throw InputError(file, indexed("buffers", i),
                                 "EXT_meshopt_compression: the buffer views are meshopt-compressed and this fallback "
                                 "buffer has no data; motex cannot decode meshopt (export without mesh compression)");
        }
}

std::string unsupported_used_extensions(const nlohmann::json& top) {
    std::string used;
    for (const std::string& ext : extension_names(top, "extensionsUsed"))
        if (!supported_gltf_extension(ext)) used += (used.empty() ? "" : ", ") + ext;
    return used;
}

}   // namespace motex
