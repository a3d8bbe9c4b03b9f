#include "server/frames_export.h"

#include <algorithm>
#include <httplib.h>
#include <vector>

#include "core/io/pc2_stream.h"
#include "core/runtime/player.h"
#include "server/ranged_body.h"
#include "server/writer_gate.h"

namespace motex::server {

void set_pc2_body(httplib::Response& res, std::shared_ptr<const MotionTexture> tex, std::shared_ptr<MorphCache> cache,
                  const Cursor& start, uint32_t n, size_t max_ranges, WriterGate* writers, std::shared_ptr<void> keep) {
    const uint32_t points = tex->vertex_count();
    const uint64_t length = pc2_size(points, n);
    auto generate = [tex, cache, start, n, points](httplib::DataSink& w) {
        const auto header = pc2_header(points, n);
        if (!w.write(reinterpret_cast<const char*>(header.data()), header.size())) return false;
        Player player(tex, cache, start);
        const size_t frame_bytes = size_t(points) * 12;
        std::vector<char> buf;
        buf.reserve(std::max<size_t>(frame_bytes, 256 << 10));
        for (uint32_t i = 0; i < n; ++i) {
            const PlayedFrame& f = player.next();
            if (buf.size() + frame_bytes > buf.capacity()) {
                if (!w.write(buf.data(), buf.size())) return false;
                buf.clear();
            }
            const char* p = reinterpret_cast<const char*>(f.positions);
            buf.insert(buf.end(), p, p + frame_bytes);
        }
        return buf.empty() || w.write(buf.data(), buf.size());
    };
    set_ranged_body(
        res, length, "application/octet-stream",
        [generate, writers, keep](uint64_t off, uint64_t len, httplib::DataSink& sink) {
            WriterGate::Hold writing(writers);
            return write_window(sink, off, len, generate);
        },
        max_ranges);
}

}   // namespace motex::server
