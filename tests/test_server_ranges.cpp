// server/byte_ranges.h and server/request_head.h: the pure parsers, at their edges.
#include <catch2/catch.hpp>

#include "server/byte_ranges.h"
#include "server/request_head.h"

using namespace motex::server;
using Kind = RangeRequest::Kind;

TEST_CASE("byte ranges: single specs clamp to the body") {
    auto r = parse_byte_ranges("bytes=0-999999", 100, 16);
    REQUIRE(r.kind == Kind::Satisfiable);
    CHECK(r.ranges == std::vector<ByteRange>{{0, 99}});
    r = parse_byte_ranges("bytes=10-", 100, 16);
    CHECK(r.ranges == std::vector<ByteRange>{{10, 99}});
    r = parse_byte_ranges("bytes=-30", 100, 16);
    CHECK(r.ranges == std::vector<ByteRange>{{70, 99}});
    r = parse_byte_ranges("bytes=-300", 100, 16);
    CHECK(r.ranges == std::vector<ByteRange>{{0, 99}});
    r = parse_byte_ranges("bytes=99-99", 100, 16);
    CHECK(r.ranges == std::vector<ByteRange>{{99, 99}});
    r = parse_byte_ranges("BYTES = 5-6 ", 100, 16);
    CHECK(r.ranges == std::vector<ByteRange>{{5, 6}});
    r = parse_byte_ranges("bytes=0-99999999999999999999999", 100, 16);   // saturates, clamps
    CHECK(r.ranges == std::vector<ByteRange>{{0, 99}});
}

TEST_CASE("byte ranges: unsatisfiable and ignored headers") {
    CHECK(parse_byte_ranges("bytes=100-", 100, 16).kind == Kind::Unsatisfiable);
    CHECK(parse_byte_ranges("bytes=100000000-", 26000, 16).kind == Kind::Unsatisfiable);
    CHECK(parse_byte_ranges("bytes=-0", 100, 16).kind == Kind::Unsatisfiable);
    CHECK(parse_byte_ranges("bytes=0-", 0, 16).kind == Kind::Unsatisfiable);
    CHECK(parse_byte_ranges("bytes=200-300,400-", 100, 16).kind == Kind::Unsatisfiable);
    // One satisfiable spec is enough.
    CHECK(parse_byte_ranges("bytes=200-300,5-6", 100, 16).ranges == std::vector<ByteRange>{{5, 6}});
    for (const char* h : {"", "items=0-5", "bytes", "bytes=", "bytes=5", "bytes=6-5", "bytes=a-b", "bytes=1-2-3",
                          "bytes=--5", "bytes=-", "bytes=+1-2", "bytes=0x1-2", "bytes=,,"}) {
        INFO(h);
        CHECK(parse_byte_ranges(h, 100, 16).kind == Kind::Ignore);
    }
}

TEST_CASE("byte ranges: many and overlapping ranges are sorted, coalesced, bounded") {
    auto r = parse_byte_ranges("bytes=50-59, 0-9,5-20,21-25, 90-", 100, 16);
    REQUIRE(r.kind == Kind::Satisfiable);
    CHECK(r.ranges == std::vector<ByteRange>{{0, 25}, {50, 59}, {90, 99}});
    std::string many = "bytes=";
    for (int i = 0; i < 17; ++i) many += std::to_string(i * 3) + "-" + std::to_string(i * 3) + ",";
    CHECK(parse_byte_ranges(many, 1000, 16).kind == Kind::Ignore);
    CHECK(parse_byte_ranges(many, 1000, 17).ranges.size() == 17);
    // The same byte 1,000 times is one range.
    std::string same = "bytes=";
    for (int i = 0; i < 1000; ++i) same += "0-0,";
    CHECK(parse_byte_ranges(same, 10, 1000).ranges == std::vector<ByteRange>{{0, 0}});
}

TEST_CASE("byte ranges: multipart length matches the parts") {
    std::vector<ByteRange> rs{{0, 9}, {20, 29}};
    uint64_t n = multipart_length("B", "application/x", rs, 100);
    std::string body;
    for (auto& r : rs)
        body += multipart_part_header("B", "application/x", r, 100) + std::string(r.size(), 'x') + "\r\n";
    body += multipart_trailer("B");
    CHECK(n == body.size());
    CHECK(body.find("Content-Range: bytes 20-29/100\r\n") != std::string::npos);
}

TEST_CASE("request head: limits and rewrites") {
    HeadLimits lim;
    lim.max_header_count = 3;
    lim.max_body_bytes = 100;
    auto v = check_request_head("GET / HTTP/1.1\r\nA: 1\r\nB: 2\r\nC: 3\r\nD: 4\r\n\r\n", lim);
    CHECK(v.status == 431);
    v = check_request_head("POST /v1/sessions HTTP/1.1\r\nContent-Encoding: gzip\r\n\r\n", lim);
    CHECK(v.status == 415);
    v = check_request_head("POST /v1/sessions HTTP/1.1\r\nContent-Length: 101\r\n\r\n", lim);
    CHECK(v.status == 413);
    v = check_request_head("PUT /v1/textures/x HTTP/1.1\r\nContent-Length: 101\r\n\r\n", lim);
    CHECK(v.status == 0);   // uploads: their own limit, checked after auth
    v = check_request_head("POST /x HTTP/1.1\r\nTransfer-Encoding: gzip, chunked\r\n\r\n", lim);
    CHECK(v.status == 400);
    v = check_request_head("POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\nContent-Length: 3\r\n\r\n", lim);
    CHECK(v.status == 400);
    v = check_request_head("POST /x HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\n", lim);
    CHECK(v.status == 400);
    v = check_request_head("POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n", lim);
    CHECK(v.status == 0);
    CHECK(v.body_cap < 100 * 2 + (64 << 10) + 1);
    v = check_request_head("POST /v1/library/reload HTTP/1.1\r\nHost: x\r\n\r\n", lim);
    CHECK(v.status == 0);
    CHECK(v.head == "POST /v1/library/reload HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n\r\n");
    v = check_request_head("GET /a HTTP/1.1\r\nRange: bytes=0-1\r\nHost: x\r\n\r\n", lim);
    CHECK(v.status == 0);
    CHECK(v.range == std::optional<std::string>("bytes=0-1"));
    CHECK(v.head == "GET /a HTTP/1.1\r\nHost: x\r\n\r\n");
    CHECK(find_head_end("GET / HTTP/1.1\r\nA: b\r\n\r\nBODY") == 24);
    CHECK(find_head_end("GET / HTTP/1.1\nA: b\n\nBODY") == 21);
    CHECK(find_head_end("GET / HTTP/1.1\r\nA: b\r\n") == std::string::npos);
}
