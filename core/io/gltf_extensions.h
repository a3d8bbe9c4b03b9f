// glTF extensions, checked on the file's JSON before tinygltf loads it: the loader fails on the
// data of an extension it does not know (compressed buffers) with an unrelated message
// ("Invalid byteLength") or, for a meshopt fallback buffer, silently reads the wrong bytes.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>

namespace motex {

// The top-level JSON of a .gltf, or of a GLB's first chunk; null when it does not parse (the
// loader then says why).
nlohmann::json gltf_top_level_json(std::span<const uint8_t> bytes, bool glb);

// Extensions the reader handles: KHR_mesh_quantization (read_accessor converts integer positions).
bool supported_gltf_extension(const std::string& name);

// Throws InputError naming the extension: an extensionsRequired entry motex cannot read
// (EXT_meshopt_compression, KHR_draco_mesh_compression, any other), or an EXT_meshopt_compression
// fallback buffer without data (even when the extension is only "used").
void check_gltf_extensions(const nlohmann::json& top, const std::string& file);

// The extensionsUsed entries motex cannot read, comma-separated ("" if none): named when the
// loader fails.
std::string unsupported_used_extensions(const nlohmann::json& top);

}   // namespace motex
