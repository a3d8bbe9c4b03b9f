#include "server/request_head.h"

#include <vector>

#include "server/http_tokens.h"

namespace motex::server {

namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

HeadVerdict reject(int status, std::string code, std::string message) {
    HeadVerdict v;
    v.status = status;
    v.code = std::move(code);
    v.message = std::move(message);
    return v;
}

std::optional<uint64_t> decimal(std::string_view s) {
    if (s.empty() || s.size() > 19) return std::nullopt;
    uint64_t v = 0;
    for (char c : s) {
        if (c < '0' || c > '9') return std::nullopt;
        v = v * 10 + uint64_t(c - '0');
    }
    return v;
}

}   // namespace

size_t find_head_end(std::string_view d) {
    for (size_t i = d.find('\n'); i != std::string_view::npos; i = d.find('\n', i + 1)) {
        if (i + 1 < d.size() && d[i + 1] == '\n') return i + 2;
        if (i + 2 < d.size() && d[i + 1] == '\r' && d[i + 2] == '\n') return i + 3;
    }
    return std::string_view::npos;
}

HeadVerdict check_request_head(std::string_view head, const HeadLimits& limits) {
    if (head.size() > limits.max_header_bytes)
        return reject(431, "header_too_large",
                      "the request head is over " + std::to_string(limits.max_header_bytes) + " bytes");
    // Split into lines (CRLF or LF); the last one is the empty line that ends the head.
    std::vector<std::string_view> lines;
    for (size_t pos = 0; pos < head.size();) {
        size_t nl = head.find('\n', pos);
        if (nl == std::string_view::npos) nl = head.size();
        std::string_view line = head.substr(pos, nl - pos);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        lines.push_back(line);
        pos = nl + 1;
    }
    while (!lines.empty() && lines.back().empty()) lines.pop_back();
    if (lines.empty()) return reject(400, "bad_request", "empty request");
    if (lines.size() - 1 > limits.max_header_count)
        return reject(431, "too_many_headers",
                      "the request has more than " + std::to_string(limits.max_header_count) + " header fields");

    const std::string_view request_line = lines[0];
    const size_t sp1 = request_line.find(' ');
    const std::string_view method = request_line.substr(0, sp1);
    std::string_view target = sp1 == std::string_view::npos ? std::string_view() : request_line.substr(sp1 + 1);
    target = target.substr(0, target.find(' '));
    const std::string_view path = target.substr(0, target.find('?'));
    const bool upload = method == "PUT" && path.substr(0, 13) == "/v1/textures/";
    const uint64_t limit = upload ? limits.max_upload_bytes : limits.max_body_bytes;

    HeadVerdict v;
    v.head.reserve(head.size() + 24);
    v.head.append(request_line).append("\r\n");
    std::optional<uint64_t> content_length;
    bool chunked = false, has_te = false, range_seen = false;
    for (size_t i = 1; i < lines.size(); ++i) {
        const std::string_view line = lines[i];
        if (line.front() == ' ' || line.front() == '\t')
            return reject(400, "bad_request", "folded header lines are not accepted");
        const size_t colon = line.find(':');
        if (colon == std::string_view::npos || colon == 0)
            return reject(400, "bad_request", "a header line has no field name");
        const std::string_view name = line.substr(0, colon), value = trim(line.substr(colon + 1));
        if (name.find_first_of(" \t") != std::string_view::npos)
            return reject(400, "bad_request", "a header field name contains whitespace");
        if (iequals(name, "Content-Encoding")) {
            if (!iequals(value, "identity"))
                return reject(415, "unsupported_media_type",
                              "request bodies with a Content-Encoding are not accepted (send them uncompressed)");
        } else if (iequals(name, "Transfer-Encoding")) {
            if (has_te || !iequals(value, "chunked"))
                return reject(400, "bad_request", "only Transfer-Encoding: chunked is accepted on requests");
            has_te = chunked = true;
        } else if (iequals(name, "Content-Length")) {
            auto n = decimal(value);
            if (!n || (content_length && *content_length != *n))
                return reject(400, "bad_request", "invalid Content-Length");
            content_length = n;
        } else if (iequals(name, "Range")) {
            if (range_seen)
                v.range.reset();   // two Range fields: ignored
            else
                v.range = std::string(value);
            range_seen = true;
            continue;   // taken out: server/ranged_body.h answers it
        }
        v.head.append(line).append("\r\n");
    }
    if (chunked && content_length)
        return reject(400, "bad_request", "Content-Length and Transfer-Encoding are exclusive");
    if (range_seen && !v.range) v.range.reset();
    if (content_length && *content_length > limit && !upload)   // uploads: the handler checks auth first
        return reject(413, "too_large", "the request body is over the limit of " + std::to_string(limit) + " bytes");
    const bool expects_body = method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE";
    if (expects_body && !content_length && !chunked) v.head.append("Content-Length: 0\r\n");
    if (chunked) v.body_cap = limit + limit / 8 + (64 << 10);   // chunk framing on top of the data
    v.body_limit = limit;
    v.head.append("\r\n");
    return v;
}

}   // namespace motex::server
