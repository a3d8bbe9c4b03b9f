// The request head (request line + header fields), checked before httplib parses it or reads
// any body: cpp-httplib 0.11.4 bounds neither header count nor chunked or compressed request
// bodies. motexd's connection loop (server/http_server.cpp) reads the head itself, bounded by
// --max-header-bytes, checks it here and hands httplib a rewritten head:
//   - more than --max-header-count fields: 431; a head over --max-header-bytes: 431;
//   - Content-Encoding other than identity: 415 (request bodies are never inflated);
//   - Transfer-Encoding other than chunked, or both it and Content-Length: 400;
//   - Content-Length over the body limit (--max-body-bytes, uploads: --max-upload-bytes): 413;
//   - a chunked body: read through a byte cap (body_cap), over it: 413;
//   - POST/PUT/PATCH/DELETE with no length at all: "Content-Length: 0" (httplib would wait for
//     the peer to close);
//   - the Range field is taken out (server/ranged_body.h answers ranges; httplib's own
//     handling regenerates a body per range and gets the edges wrong).
// check_request_head is a pure function (fuzzed).
#pragma once
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace motex::server {

struct HeadLimits {
    size_t max_header_bytes = 64 << 10;
    size_t max_header_count = 100;
    uint64_t max_body_bytes = 1 << 20;   // every request but uploads
    uint64_t max_upload_bytes = uint64_t(512) << 20;
};

struct HeadVerdict {
    int status = 0;                     // 0: accepted; else the error status to answer with
    std::string code, message;          // the JSON error's code and message
    std::string head;                   // accepted: the head to give httplib
    std::optional<std::string> range;   // the Range value, if any (one field)
    uint64_t body_cap = UINT64_MAX;     // bytes of body (as sent) httplib may read
    uint64_t body_limit = 0;            // the limit the cap enforces, for the 413 message
};

// Where the head ends: the index just past the empty line ("\r\n\r\n" or "\n\n"), or npos.
size_t find_head_end(std::string_view data);

// `head`: the bytes up to find_head_end.
HeadVerdict check_request_head(std::string_view head, const HeadLimits& limits);

// Per-request state the connection loop shares with the handlers (same thread): part of the
// connection's ConnectionContext (server/connection_context.h).
struct RequestContext {
    std::optional<std::string> range;
    bool body_over_limit = false;
    uint64_t body_limit = 0;
    // Set just before httplib writes the response head when body bytes follow it: the head goes
    // out with MSG_MORE and shares its segment with the body's first bytes (SocketStream::write).
    bool body_follows = false;
};
RequestContext& request_context();

}   // namespace motex::server
