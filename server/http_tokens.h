// Small pieces of HTTP token syntax shared by the pure parsers of request heads and Range fields
// (server/request_head.cpp, server/byte_ranges.cpp), which must not depend on httplib.
#pragma once
#include <cctype>
#include <string_view>

namespace motex::server {

// ASCII case-insensitive equality (field names, units and codings are case-insensitive).
inline bool iequals(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
            return false;
    return true;
}

}   // namespace motex::server
