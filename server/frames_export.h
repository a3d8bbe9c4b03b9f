// frames?format=pc2 bodies, produced in bounded pieces: the header, then each frame's positions
// as a fresh Player plays them from the start cursor (a ~256 KiB buffer, whatever n is), so an
// n=10000 answer holds no more memory than an n=1 one. Ranges: server/ranged_body.h.
#pragma once
#include <cstdint>
#include <memory>

#include "core/runtime/cursor.h"
#include "core/runtime/morph_cache.h"
#include "core/runtime/motion_texture.h"
#include "server/httplib_fwd.h"

namespace motex::server {

class WriterGate;

void set_pc2_body(httplib::Response& res, std::shared_ptr<const MotionTexture> tex, std::shared_ptr<MorphCache> cache,
                  const Cursor& start, uint32_t n, size_t max_ranges, WriterGate* writers, std::shared_ptr<void> keep);

}   // namespace motex::server
