// A PC2 file written in pieces: its 32-byte header (the same bytes pc2_bytes() starts with),
// then samples x points x float32 xyz appended by the caller as they are produced.
#pragma once
#include <array>
#include <cstdint>

namespace motex {

constexpr uint64_t kPc2HeaderBytes = 32;
std::array<uint8_t, kPc2HeaderBytes> pc2_header(uint32_t points, uint32_t samples);
// Header plus samples x points x 12 bytes.
constexpr uint64_t pc2_size(uint32_t points, uint64_t samples) {
    return kPc2HeaderBytes + uint64_t(points) * 12 * samples;
}

}   // namespace motex
