#include "server/ranged_body.h"

#include <algorithm>
#include <httplib.h>
#include <memory>

#include "server/byte_ranges.h"
#include "server/params.h"
#include "server/request_head.h"
#include "server/secure_random.h"

namespace motex::server {

bool write_window(httplib::DataSink& sink, uint64_t offset, uint64_t length,
                  const std::function<bool(httplib::DataSink&)>& generate) {
    uint64_t pos = 0, sent = 0;
    bool failed = false;
    httplib::DataSink window;
    window.write = [&](const char* d, size_t l) {
        const uint64_t lo = std::max(pos, offset), hi = std::min(pos + l, offset + length);
        if (lo < hi && !failed) {
            if (sink.write(d + (lo - pos), size_t(hi - lo)))
                sent += hi - lo;
            else
                failed = true;
        }
        pos += l;
        return !failed && pos < offset + length;   // past the window: stop generating
    };
    window.is_writable = sink.is_writable;
    generate(window);
    return !failed && sent == length;
}

void set_ranged_body(httplib::Response& res, uint64_t length, const std::string& content_type, BodyProducer produce,
                     size_t max_ranges) {
    const auto& header = request_context().range;
    RangeRequest rr = parse_byte_ranges(header ? *header : std::string_view(), length, max_ranges);
    res.set_header("Accept-Ranges", "bytes");
    if (rr.kind == RangeRequest::Kind::Ignore) {
        res.set_content_provider(
            size_t(length), content_type,
            [produce](size_t off, size_t len, httplib::DataSink& sink) { return produce(off, len, sink); });
        return;
    }
    if (rr.kind == RangeRequest::Kind::Unsatisfiable) {
        res.set_header("Content-Range", "bytes */" + std::to_string(length));
        send_error(res, 416, "range_not_satisfiable",
                   "no range of '" + *header + "' is inside the body of " + std::to_string(length) + " bytes");
        return;
    }
    res.status = 206;
    if (rr.ranges.size() == 1) {
        const ByteRange r = rr.ranges[0];
        res.set_header(
            "Content-Range",
            "bytes " + std::to_string(r.first) + "-" + std::to_string(r.last) + "/" + std::to_string(length));
        res.set_content_provider(size_t(r.size()), content_type,
                                 [produce, r](size_t off, size_t len, httplib::DataSink& sink) {
                                     return produce(r.first + off, len, sink);
                                 });
        return;
    }
    auto ranges = std::make_shared<std::vector<ByteRange>>(std::move(rr.ranges));
    const std::string boundary = random_hex(12);
    const uint64_t total = multipart_length(boundary, content_type, *ranges, length);
    res.set_content_provider(
        size_t(total), "multipart/byteranges; boundary=" + boundary,
        [produce, ranges, boundary, content_type, length](size_t off, size_t, httplib::DataSink& sink) {
            if (off != 0) return false;   // written in one call or not at all
            size_t idx = 0;
            bool in_part = false, failed = false;
            uint64_t pos = ranges->front().first;
            auto out = [&](const char* d, size_t l) {
                if (!failed && !sink.write(d, l)) failed = true;
            };
            httplib::DataSink split;
            split.write = [&](const char* d, size_t l) {
                while (l > 0 && idx < ranges->size() && !failed) {
                    const ByteRange& r = (*ranges)[idx];
                    if (pos < r.first) {   // a gap between parts
                        const size_t skip = size_t(std::min<uint64_t>(l, r.first - pos));
                        d += skip, l -= skip, pos += skip;
                        continue;
                    }
                    if (!in_part) {
                        const std::string h = multipart_part_header(boundary, content_type, r, length);
                        out(h.data(), h.size());
                        in_part = true;
                    }
                    const size_t take = size_t(std::min<uint64_t>(l, r.last + 1 - pos));
                    out(d, take);
                    d += take, l -= take, pos += take;
                    if (pos == r.last + 1) {
                        out("\r\n", 2);
                        in_part = false;
                        ++idx;
                    }
                }
                return !failed && idx < ranges->size();
            };
            split.is_writable = sink.is_writable;
            const uint64_t first = ranges->front().first;
            produce(first, ranges->back().last + 1 - first, split);
            if (failed || idx < ranges->size()) return false;
            const std::string t = multipart_trailer(boundary);
            return sink.write(t.data(), t.size());
        });
}

}   // namespace motex::server
