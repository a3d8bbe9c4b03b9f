// Tiny crafted glTF files for the hostile-input tests: a one-triangle mesh with one POSITION
// morph target and an animation of its weight, as JSON plus a BIN chunk, which a test then
// edits (a uri out of the folder, a key at 3e38 s, an accessor of 1e8 elements...).
#pragma once
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace motex::test {

struct CraftedGltf {
    nlohmann::json json;
    std::vector<uint8_t> bin;

    // Key times (seconds) of the weight animation; values 0, 1, 0, 1...
    explicit CraftedGltf(std::vector<float> times = {0.0f, 1.0f}, float coordinate = 1.0f) {
        std::vector<float> floats = {0, 0, 0,    coordinate, 0, 0,    0, coordinate, 0,       // base triangle
                                     0, 0, 0.5f, 0,          0, 0.5f, 0, 0,          0.5f};   // target: +z
        for (float t : times) floats.push_back(t);
        for (size_t k = 0; k < times.size(); ++k) floats.push_back(float(k % 2));
        bin.resize(floats.size() * 4);
        std::memcpy(bin.data(), floats.data(), bin.size());
        const size_t keys = times.size();
        json = {{"asset", {{"version", "2.0"}}},
                {"scene", 0},
                {"scenes", {{{"nodes", {0}}}}},
                {"nodes", {{{"mesh", 0}}}},
                {"meshes",
                 {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"targets", {{{"POSITION", 1}}}}}}},
                   {"weights", {0.0}}}}},
                {"buffers", {{{"byteLength", bin.size()}}}},
                {"bufferViews",
                 {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
                  {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 36}},
                  {{"buffer", 0}, {"byteOffset", 72}, {"byteLength", keys * 4}},
                  {{"buffer", 0}, {"byteOffset", 72 + keys * 4}, {"byteLength", keys * 4}}}},
                {"accessors",
                 {{{"bufferView", 0},
                   {"componentType", 5126},
                   {"count", 3},
                   {"type", "VEC3"},
                   {"min", {0, 0, 0}},
                   {"max", {coordinate, coordinate, 0}}},
                  {{"bufferView", 1},
                   {"componentType", 5126},
                   {"count", 3},
                   {"type", "VEC3"},
                   {"min", {0, 0, 0.5}},
                   {"max", {0, 0, 0.5}}},
                  {{"bufferView", 2},
                   {"componentType", 5126},
                   {"count", keys},
                   {"type", "SCALAR"},
                   {"min", {times.front()}},
                   {"max", {times.back()}}},
                  {{"bufferView", 3}, {"componentType", 5126}, {"count", keys}, {"type", "SCALAR"}}}},
                {"animations",
                 {{{"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}}},
                   {"samplers", {{{"input", 2}, {"output", 3}, {"interpolation", "LINEAR"}}}}}}}};
    }

    // A second buffer read from `uri` (the attack: "../../../../etc/passwd"), used by an accessor.
    CraftedGltf& external_buffer(const std::string& uri, size_t byte_length) {
        json["buffers"].push_back({{"uri", uri}, {"byteLength", byte_length}});
        json["bufferViews"].push_back({{"buffer", 1}, {"byteOffset", 0}, {"byteLength", 36}});
        json["accessors"][1]["bufferView"] = json["bufferViews"].size() - 1;   // target positions from it
        return *this;
    }

    std::vector<uint8_t> glb() const {
        std::string text = json.dump();
        while (text.size() % 4) text += ' ';
        std::vector<uint8_t> b = bin;
        while (b.size() % 4) b.push_back(0);
        std::vector<uint8_t> out;
        auto u32 = [&](uint32_t v) {
            for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
        };
        out.insert(out.end(), {'g', 'l', 'T', 'F'});
        u32(2);
        u32(uint32_t(12 + 8 + text.size() + 8 + b.size()));
        u32(uint32_t(text.size()));
        u32(0x4E4F534A);   // JSON
        out.insert(out.end(), text.begin(), text.end());
        u32(uint32_t(b.size()));
        u32(0x004E4942);   // BIN
        out.insert(out.end(), b.begin(), b.end());
        return out;
    }
};

}   // namespace motex::test
