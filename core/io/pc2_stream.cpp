#include "core/io/pc2_stream.h"

#include <cstring>

namespace motex {

std::array<uint8_t, kPc2HeaderBytes> pc2_header(uint32_t points, uint32_t samples) {
    // "POINTCACHE2\0", int32 version 1, int32 points, float32 start 0, float32 rate 1, int32 samples
    // (little-endian, as pc2_bytes writes them on this host).
    std::array<uint8_t, kPc2HeaderBytes> h{};
    std::memcpy(h.data(), "POINTCACHE2\0", 12);
    const int32_t version = 1, p = int32_t(points), s = int32_t(samples);
    const float start = 0, rate = 1;
    std::memcpy(h.data() + 12, &version, 4);
    std::memcpy(h.data() + 16, &p, 4);
    std::memcpy(h.data() + 20, &start, 4);
    std::memcpy(h.data() + 24, &rate, 4);
    std::memcpy(h.data() + 28, &s, 4);
    return h;
}

}   // namespace motex
