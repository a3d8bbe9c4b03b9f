// A GLB's two chunks (JSON and BIN), checked against the container header, for tests that read
// what motex's GLB writer produced.
#pragma once
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <vector>

namespace motex::test {

struct Glb {
    nlohmann::json json;
    std::vector<uint8_t> bin;
};

inline Glb split_glb(const std::vector<uint8_t>& b) {
    auto u32 = [&](size_t at) {
        uint32_t v;
        std::memcpy(&v, b.data() + at, 4);
        return v;
    };
    REQUIRE(b.size() >= 28);
    REQUIRE(u32(0) == 0x46546C67);
    REQUIRE(u32(8) == b.size());
    const uint32_t jl = u32(12);
    REQUIRE(b.size() >= 28 + size_t(jl));
    Glb g;
    g.json = nlohmann::json::parse(b.begin() + 20, b.begin() + 20 + jl);
    const uint32_t bl = u32(20 + jl);
    REQUIRE(b.size() >= 28 + size_t(jl) + bl);
    g.bin.assign(b.begin() + 28 + jl, b.begin() + 28 + jl + bl);
    return g;
}

}   // namespace motex::test
