// Responses whose body is produced, not stored, answered with Range support (server/byte_ranges.h):
// 200 in full, 206 with one Content-Range, 206 multipart/byteranges, or 416 with
// "Content-Range: bytes */<length>" and a JSON error. A body is produced at most once per
// response: multipart parts come from one pass over the (sorted, coalesced) ranges.
#pragma once
#include <cstdint>
#include <functional>
#include <string>

#include "server/httplib_fwd.h"

namespace motex::server {

// Writes bytes [offset, offset + length) of the body to `sink`; false if it could not.
using BodyProducer = std::function<bool(uint64_t offset, uint64_t length, httplib::DataSink& sink)>;

// Answers with a body of `length` bytes, honoring this request's Range (request_context()).
void set_ranged_body(httplib::Response& res, uint64_t length, const std::string& content_type, BodyProducer produce,
                     size_t max_ranges);

// For producers that generate the whole body from its start: forwards only bytes
// [offset, offset + length) of what `generate` writes, and stops it past them. True if the
// whole window went out.
bool write_window(httplib::DataSink& sink, uint64_t offset, uint64_t length,
                  const std::function<bool(httplib::DataSink&)>& generate);

}   // namespace motex::server
