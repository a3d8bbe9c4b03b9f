#include "server/byte_ranges.h"

#include <algorithm>
#include <limits>
#include <optional>

#include "server/http_tokens.h"

namespace motex::server {

namespace {

constexpr uint64_t kMax = std::numeric_limits<uint64_t>::max();

bool is_ows(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
    while (!s.empty() && is_ows(s.front())) s.remove_prefix(1);
    while (!s.empty() && is_ows(s.back())) s.remove_suffix(1);
    return s;
}

// 1*DIGIT; saturates at 2^64-1 (a huge position is simply past the end).
std::optional<uint64_t> digits(std::string_view s) {
    if (s.empty()) return std::nullopt;
    uint64_t v = 0;
    for (char c : s) {
        if (c < '0' || c > '9') return std::nullopt;
        const uint64_t d = uint64_t(c - '0');
        v = v > (kMax - d) / 10 ? kMax : v * 10 + d;
    }
    return v;
}

}   // namespace

RangeRequest parse_byte_ranges(std::string_view header, uint64_t length, size_t max_ranges) {
    RangeRequest out;
    header = trim(header);
    const size_t eq = header.find('=');
    if (header.empty() || eq == std::string_view::npos) return out;
    if (!iequals(trim(header.substr(0, eq)), "bytes")) return out;   // other units: ignored

    std::vector<ByteRange> ranges;
    size_t specs = 0;
    std::string_view rest = header.substr(eq + 1);
    while (!rest.empty()) {
        const size_t comma = rest.find(',');
        std::string_view spec = trim(rest.substr(0, comma));
        rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
        if (spec.empty()) continue;   // #rule lists allow empty elements
        if (++specs > max_ranges) return {};
        const size_t dash = spec.find('-');
        if (dash == std::string_view::npos) return {};
        const std::string_view a = spec.substr(0, dash), b = spec.substr(dash + 1);
        if (a.empty()) {   // suffix: the last N bytes
            auto n = digits(b);
            if (!n) return {};
            if (*n == 0 || length == 0) continue;   // unsatisfiable spec
            ranges.push_back({length > *n ? length - *n : 0, length - 1});
            continue;
        }
        auto first = digits(a);
        if (!first) return {};
        uint64_t last = kMax;
        if (!b.empty()) {
            auto l = digits(b);
            if (!l || *l < *first) return {};   // invalid spec: the whole header is invalid
            last = *l;
        }
        if (*first >= length) continue;   // unsatisfiable spec
        ranges.push_back({*first, std::min(last, length - 1)});
    }
    if (specs == 0) return {};
    if (ranges.empty()) {
        out.kind = RangeRequest::Kind::Unsatisfiable;
        return out;
    }
    std::sort(ranges.begin(), ranges.end(), [](const ByteRange& x, const ByteRange& y) { return x.first < y.first; });
    for (const ByteRange& r : ranges) {
        if (!out.ranges.empty() && r.first <= out.ranges.back().last + 1)   // overlaps or touches
            out.ranges.back().last = std::max(out.ranges.back().last, r.last);
        else
            out.ranges.push_back(r);
    }
    out.kind = RangeRequest::Kind::Satisfiable;
    return out;
}

std::string multipart_part_header(std::string_view boundary, std::string_view content_type, const ByteRange& r,
                                  uint64_t length) {
    std::string h = "--";
    h += boundary;
    h += "\r\n";
    if (!content_type.empty()) {
        h += "Content-Type: ";
        h += content_type;
        h += "\r\n";
    }
    h += "Content-Range: bytes " + std::to_string(r.first) + "-" + std::to_string(r.last) + "/" +
        std::to_string(length) + "\r\n\r\n";
    return h;
}

std::string multipart_trailer(std::string_view boundary) { return "--" + std::string(boundary) + "--\r\n"; }

uint64_t multipart_length(std::string_view boundary, std::string_view content_type,
                          const std::vector<ByteRange>& ranges, uint64_t length) {
    uint64_t total = 0;
    for (const ByteRange& r : ranges)
        total += multipart_part_header(boundary, content_type, r, length).size() + r.size() + 2;
    return total + multipart_trailer(boundary).size();
}

}   // namespace motex::server
