// A textured glTF source in memory (issue 12): the tiny waving sheet (tiny_mesh.h) with
// TEXCOORD_0 and a material whose base color and normal textures are small PNGs made here (no
// image library: stored deflate blocks). For the .mtex / glTF seeds and the surface tests.
#pragma once
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "core/offline/mesh_sequence.h"
#include "fuzz/tiny_mesh.h"

namespace motex::fuzz {

namespace png_detail {
inline uint32_t crc32(const uint8_t* p, size_t n, uint32_t c = 0xffffffffu) {
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c;
}
inline void be32(std::vector<uint8_t>& o, uint32_t v) {
    for (int i = 3; i >= 0; --i) o.push_back(uint8_t(v >> (8 * i)));
}
inline void chunk(std::vector<uint8_t>& o, const char* type, const std::vector<uint8_t>& data) {
    be32(o, uint32_t(data.size()));
    const size_t start = o.size();
    o.insert(o.end(), type, type + 4);
    o.insert(o.end(), data.begin(), data.end());
    be32(o, crc32(o.data() + start, o.size() - start) ^ 0xffffffffu);
}
}   // namespace png_detail

// An RGB8 PNG of `w` x `h` pixels (rgb: 3 bytes per pixel, rows top to bottom).
inline std::vector<uint8_t> png_rgb(uint32_t w, uint32_t h, const std::vector<uint8_t>& rgb) {
    using namespace png_detail;
    std::vector<uint8_t> raw;   // each row: filter byte 0, then the pixels
    for (uint32_t y = 0; y < h; ++y) {
        raw.push_back(0);
        raw.insert(raw.end(), rgb.begin() + std::ptrdiff_t(y * w * 3), rgb.begin() + std::ptrdiff_t((y + 1) * w * 3));
    }
    std::vector<uint8_t> z = {0x78, 0x01};   // zlib, stored blocks of at most 65535 bytes
    for (size_t at = 0; at < raw.size() || at == 0; at += 65535) {
        const size_t n = std::min<size_t>(65535, raw.size() - at);
        z.push_back(at + n >= raw.size() ? 1 : 0);
        z.insert(z.end(), {uint8_t(n), uint8_t(n >> 8), uint8_t(~n), uint8_t(~n >> 8)});
        z.insert(z.end(), raw.begin() + std::ptrdiff_t(at), raw.begin() + std::ptrdiff_t(at + n));
        if (raw.empty()) break;
    }
    uint32_t a = 1, b = 0;   // adler32
    for (uint8_t x : raw) a = (a + x) % 65521, b = (b + a) % 65521;
    be32(z, (b << 16) | a);
    std::vector<uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    std::vector<uint8_t> ihdr;
    be32(ihdr, w);
    be32(ihdr, h);
    ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});   // 8-bit RGB, deflate, no filter, no interlace
    chunk(out, "IHDR", ihdr);
    chunk(out, "IDAT", z);
    chunk(out, "IEND", {});
    return out;
}

// A `n` x `n` checkerboard of two colours.
inline std::vector<uint8_t> checker_png(uint32_t n, uint8_t r0, uint8_t g0, uint8_t b0) {
    std::vector<uint8_t> rgb;
    for (uint32_t y = 0; y < n; ++y)
        for (uint32_t x = 0; x < n; ++x) {
            const bool on = ((x / 2) + (y / 2)) % 2 == 0;
            rgb.insert(rgb.end(), {on ? r0 : uint8_t(255), on ? g0 : uint8_t(255), on ? b0 : uint8_t(255)});
        }
    return png_rgb(n, n, rgb);
}

// tiny_sequence with UVs (the sheet's rest position scaled to [0, 1]) and a material: base
// color and normal textures (two PNGs, one sampler), factors, MASK, double-sided.
inline MeshSequence tiny_textured_sequence(uint32_t frames = 24) {
    MeshSequence s = tiny_sequence(frames);
    s.name = "tiny-textured";
    for (uint32_t v = 0; v < s.vertex_count; ++v) s.uv0.insert(s.uv0.end(), {float(v % 4) / 3, float(v / 4) / 2});
    s.material.images = {checker_png(8, 200, 40, 40), checker_png(4, 128, 128, 255)};
    s.material.doc = {{"material",
                       {{"name", "sheet"},
                        {"pbrMetallicRoughness",
                         {{"baseColorFactor", {1.0, 0.9, 0.8, 1.0}},
                          {"metallicFactor", 0.0},
                          {"roughnessFactor", 0.7},
                          {"baseColorTexture", {{"index", 0}}}}},
                        {"normalTexture", {{"index", 1}, {"scale", 0.5}}},
                        {"emissiveFactor", {0.1, 0.0, 0.0}},
                        {"alphaMode", "MASK"},
                        {"alphaCutoff", 0.25},
                        {"doubleSided", true}}},
                      {"textures", {{{"source", 0}, {"sampler", 0}}, {{"source", 1}, {"sampler", 0}}}},
                      {"samplers", {{{"magFilter", 9728}, {"minFilter", 9987}, {"wrapS", 10497}, {"wrapT", 33648}}}},
                      {"images",
                       {{{"mimeType", "image/png"}, {"byteLength", s.material.images[0].size()}},
                        {{"mimeType", "image/png"}, {"byteLength", s.material.images[1].size()}}}}};
    return s;
}

}   // namespace motex::fuzz
