#include "core/format/mtex_layout.h"

#include <cstdio>

namespace motex::mtex_layout {

std::string fourcc_name(uint32_t id) {
    std::string s(4, ' ');
    for (int i = 0; i < 4; ++i) {
        const char c = char((id >> (8 * i)) & 0xff);
        if (c < 0x20 || c > 0x7e) {
            char hex[16];
            std::snprintf(hex, sizeof hex, "0x%08x", id);
            return hex;
        }
        s[size_t(i)] = c;
    }
    return s;
}

}   // namespace motex::mtex_layout
