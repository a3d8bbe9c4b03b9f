// Range header parsing (server/byte_ranges.h): whatever the header, a satisfiable answer holds
// at most max_ranges sorted, disjoint, non-adjacent ranges inside the body, and the multipart
// length matches the parts it frames. The first 8 input bytes are the body length (mod 2^40),
// the next one max_ranges; the rest is the header value.
#include <cstring>

#include "server/byte_ranges.h"

using motex::server::RangeRequest;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 9) return 0;
    uint64_t length = 0;
    std::memcpy(&length, data, 8);
    length &= (uint64_t(1) << 40) - 1;
    const size_t max_ranges = data[8];
    const std::string_view header(reinterpret_cast<const char*>(data + 9), size - 9);
    const RangeRequest r = motex::server::parse_byte_ranges(header, length, max_ranges);
    if (r.kind != RangeRequest::Kind::Satisfiable) return 0;
    if (r.ranges.empty() || r.ranges.size() > max_ranges) __builtin_trap();
    uint64_t parts = 0;
    for (size_t i = 0; i < r.ranges.size(); ++i) {
        const auto& b = r.ranges[i];
        if (b.first > b.last || b.last >= length) __builtin_trap();
        if (i > 0 && b.first <= r.ranges[i - 1].last + 1) __builtin_trap();   // sorted, apart
        parts += motex::server::multipart_part_header("B", "application/octet-stream", b, length).size() + b.size() + 2;
    }
    if (motex::server::multipart_length("B", "application/octet-stream", r.ranges, length) !=
        parts + motex::server::multipart_trailer("B").size())
        __builtin_trap();
    return 0;
}
