// A glTF primitive's material, read for carrying through a texture into GLB exports (issue 12):
// the glTF's JSON and bytes are hostile, the result is a material document that
// material_problem (core/format/surface.h) accepts, or an InputError naming the file and the
// JSON path at fault.
#pragma once
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <string>

#include "core/format/surface.h"
#include "core/io/gltf_files.h"

namespace motex {

// The bytes of buffer view `view`, bounds-checked against its buffer (throws InputError).
using GltfViewBytes = std::function<std::span<const uint8_t>(int view, const std::string& where)>;

// Material `index` of the glTF whose top-level JSON is `top`, as a material document: the
// fields surface.h lists (extensions and extras are dropped); a texture slot reading a
// TEXCOORD other than 0, or any slot when the primitive has no TEXCOORD_0 (`has_uv0` false), or
// one whose texture has no core "source" (an extension's image format), is left out. Image
// bytes come from a buffer view (`view`), a data: URI, or a file inside `access`'s folder (the
// same rule as buffers: gltf_files.h); they must be PNG or JPEG, together at most
// `max_image_bytes` (checked before reading a file or decoding a data: URI).
SurfaceMaterial read_gltf_material(const nlohmann::json& top, int index, bool has_uv0, const std::string& file,
                                   FolderAccess& access, const GltfViewBytes& view, uint64_t max_image_bytes);

// A uri's %XX escapes decoded (glTF uris are URI-encoded); a malformed escape stays as is.
std::string uri_decode(const std::string& uri);

}   // namespace motex
