// A glTF source's surface, carried from the loader (core/io/gltf_surface.h) through the .mtex
// (sections UV0, MATL, MIMG: core/format/mtex_layout.h) to the GLB writer (issue 12): per-vertex
// TEXCOORD_0 and the primitive's one material with its textures, samplers and images.
//
// The material document (MATL's JSON), a subset of glTF that the GLB writer copies verbatim:
//   {"material": {"name"?, "pbrMetallicRoughness"?: {"baseColorFactor"? [4 in 0..1],
//                  "metallicFactor"?, "roughnessFactor"? (0..1), "baseColorTexture"?,
//                  "metallicRoughnessTexture"?}, "normalTexture"? (+ "scale"),
//                  "occlusionTexture"? (+ "strength" 0..1), "emissiveTexture"?,
//                  "emissiveFactor"? [3 in 0..1], "alphaMode"? OPAQUE|MASK|BLEND,
//                  "alphaCutoff"? >= 0, "doubleSided"? bool},
//    "textures": [{"source": image, "sampler"?: sampler}],
//    "samplers": [{"magFilter"?, "minFilter"?, "wrapS"?, "wrapT"?}   (glTF's enums)],
//    "images":   [{"mimeType": "image/png" | "image/jpeg", "byteLength": n}]}
// A texture reference is {"index": i} (+ "scale" / "strength"), i into "textures"; it always
// reads TEXCOORD_0 (no "texCoord"). Image i's bytes follow image i-1's in MIMG. Nothing else
// is allowed (no extensions, no extras): the bytes are hostile and end up in every GLB.
#pragma once
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace motex {

inline constexpr size_t kMaxMaterialJsonBytes = 64 * 1024;
inline constexpr size_t kMaxMaterialImages = 5;   // one per texture slot of a glTF material
inline constexpr size_t kMaxMaterialTextures = 5, kMaxMaterialSamplers = 5;
// All images of a material together: they are copied into every GLB export.
inline constexpr uint64_t kMaxMaterialImageBytes = uint64_t(64) << 20;
// |u|, |v| bound: far beyond any wrapping use, small enough that float keeps sub-texel steps.
inline constexpr double kMaxTexcoord = 1e6;

// A material and its images, owned (the loader's output, the builder's input).
struct SurfaceMaterial {
    nlohmann::json doc;                         // the document above; null: no material
    std::vector<std::vector<uint8_t>> images;   // doc["images"].size() PNG / JPEG files

    bool empty() const { return doc.is_null(); }
    std::vector<std::span<const uint8_t>> image_spans() const { return {images.begin(), images.end()}; }
};

// "image/png" or "image/jpeg" by the file's magic bytes, "" for anything else.
std::string image_mime_type(std::span<const uint8_t> bytes);

// "" when `doc` is a valid material document whose images are `images` (count, byte lengths,
// magic bytes matching mimeType, total within kMaxMaterialImageBytes); otherwise what is wrong,
// naming its JSON path ("material.pbrMetallicRoughness.baseColorFactor[1] must be in [0, 1]").
std::string material_problem(const nlohmann::json& doc, std::span<const std::span<const uint8_t>> images);

// MATL's text as JSON, bounded: at most kMaxMaterialJsonBytes and nesting depth 6. Throws
// std::runtime_error saying why (the reader adds file and offset).
nlohmann::json parse_material_json(std::string_view text);

// "" when `uv` (2 floats per vertex) are all finite and within kMaxTexcoord, else which vertex is not.
std::string texcoord_problem(std::span<const float> uv);

}   // namespace motex
