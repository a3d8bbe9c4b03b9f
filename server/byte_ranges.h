// HTTP Range requests (RFC 9110 §14): one parser, a pure function (fuzzed), and the multipart
// framing of 206 answers with several ranges.
//
// Ranges are clamped to the body, sorted and coalesced (overlapping or adjacent ranges become
// one: RFC 9110 §14.2 allows it), so a body is produced at most once per request whatever the
// header asks: many or overlapping ranges cannot amplify CPU or bytes sent.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace motex::server {

struct ByteRange {
    uint64_t first = 0;   // inclusive
    uint64_t last = 0;    // inclusive
    uint64_t size() const { return last - first + 1; }
    bool operator==(const ByteRange&) const = default;
};

struct RangeRequest {
    enum class Kind {
        Ignore,          // no header, another unit, malformed, or over max_ranges: answer 200 in full
        Satisfiable,     // ranges: sorted, disjoint, non-adjacent, inside [0, length)
        Unsatisfiable,   // 416 with Content-Range: bytes */length
    };
    Kind kind = Kind::Ignore;
    std::vector<ByteRange> ranges;
};

// `header` is the Range field value (empty: no header); `length` the full body length;
// `max_ranges` the most range-specs accepted (more: Ignore).
RangeRequest parse_byte_ranges(std::string_view header, uint64_t length, size_t max_ranges);

// Multipart/byteranges framing (the same layout httplib writes): each part is
// part_header(...) + bytes + "\r\n", the body ends with multipart_trailer(boundary).
std::string multipart_part_header(std::string_view boundary, std::string_view content_type, const ByteRange& r,
                                  uint64_t length);
std::string multipart_trailer(std::string_view boundary);
uint64_t multipart_length(std::string_view boundary, std::string_view content_type,
                          const std::vector<ByteRange>& ranges, uint64_t length);

}   // namespace motex::server
