// Request validation (server/params.h): ids, strict numbers, query parameters and error bodies.
#include <catch2/catch.hpp>
#include <httplib.h>
#include <limits>
#include <nlohmann/json.hpp>

#include "server/params.h"

using namespace motex::server;

TEST_CASE("valid_id accepts [A-Za-z0-9._-] without a leading dot, 1..128 bytes", "[params]") {
    CHECK(valid_id("horse-gallop"));
    CHECK(valid_id("a.b_c-1"));
    CHECK(valid_id(std::string(128, 'x')));
    CHECK_FALSE(valid_id(""));
    CHECK_FALSE(valid_id(std::string(129, 'x')));
    CHECK_FALSE(valid_id(".hidden"));
    CHECK_FALSE(valid_id(".."));
    CHECK_FALSE(valid_id("a/b"));
    CHECK_FALSE(valid_id("a b"));
    CHECK_FALSE(valid_id("a%2f"));
    CHECK_FALSE(valid_id(std::string("a\0b", 3)));
    CHECK_THROWS_AS(check_id("a/b", "id"), ApiError);
    try {
        check_id("..", "session");
    } catch (const ApiError& e) {
        CHECK(e.status == 400);
        CHECK(e.parameter == "session");
    }
}

TEST_CASE("parse_u64 is strict decimal without overflow", "[params]") {
    CHECK(parse_u64("0") == 0u);
    CHECK(parse_u64("18446744073709551615") == std::numeric_limits<uint64_t>::max());
    CHECK_FALSE(parse_u64("18446744073709551616"));
    CHECK_FALSE(parse_u64(""));
    CHECK_FALSE(parse_u64("-1"));
    CHECK_FALSE(parse_u64("+1"));
    CHECK_FALSE(parse_u64(" 1"));
    CHECK_FALSE(parse_u64("1 "));
    CHECK_FALSE(parse_u64("0x10"));
    CHECK_FALSE(parse_u64("1e3"));
}

TEST_CASE("parse_i64 and parse_number", "[params]") {
    CHECK(parse_i64("-5") == -5);
    CHECK(parse_i64("9223372036854775807") == std::numeric_limits<int64_t>::max());
    CHECK_FALSE(parse_i64("9223372036854775808"));
    CHECK_FALSE(parse_i64("1.5"));
    CHECK(parse_i64("-9223372036854775808") == std::numeric_limits<int64_t>::min());
    CHECK_FALSE(parse_i64("-9223372036854775809"));
    CHECK_FALSE(parse_i64(""));
    CHECK_FALSE(parse_i64("-"));
    CHECK_FALSE(parse_i64("--1"));
    CHECK_FALSE(parse_i64("+1"));
    CHECK_FALSE(parse_i64("1-"));
    CHECK(parse_number("2.5") == 2.5);
    CHECK(parse_number("-3") == -3.0);
    CHECK_FALSE(parse_number("nan"));
    CHECK_FALSE(parse_number("inf"));
    CHECK_FALSE(parse_number("1e999"));
    CHECK_FALSE(parse_number(""));
    CHECK_FALSE(parse_number("2.5x"));
}

TEST_CASE("query parameters: present, missing, ranges", "[params]") {
    httplib::Request req;
    req.params.emplace("n", "12");
    req.params.emplace("empty", "");
    req.params.emplace("fps", "29.97");
    req.params.emplace("bad", "12abc");
    CHECK(query(req, "n") == "12");
    CHECK(query(req, "empty") == "");   // present but empty counts as present
    CHECK_FALSE(query(req, "missing"));
    CHECK(query_int_range(req, "n", 0, 1, 100) == 12);
    CHECK(query_int_range(req, "missing", 7, 1, 100) == 7);
    CHECK_THROWS_AS(query_int_range(req, "n", 0, 1, 10), ApiError);
    CHECK_THROWS_AS(query_int_range(req, "bad", 0, 1, 100), ApiError);
    CHECK(query_number_range(req, "fps", 30, 1, 120) == Approx(29.97));
    CHECK_THROWS_AS(query_number_range(req, "fps", 30, 30, 120), ApiError);
    CHECK(query_u64(req, "n", 0) == 12u);
    CHECK(query_u64(req, "missing", 5) == 5u);
    try {
        query_u64(req, "bad", 0);
        FAIL("no throw");
    } catch (const ApiError& e) {
        CHECK(e.status == 400);
        CHECK(e.code == "bad_parameter");
        CHECK(e.parameter == "bad");
    }
}

TEST_CASE("error bodies are JSON naming the code, message and parameter", "[params]") {
    auto j = nlohmann::json::parse(error_body("bad_parameter", "n is \"wrong\"", "n"));
    CHECK(j["error"]["code"] == "bad_parameter");
    CHECK(j["error"]["message"] == "n is \"wrong\"");
    CHECK(j["error"]["parameter"] == "n");
    auto k = nlohmann::json::parse(error_body("not_found", "no such texture"));
    CHECK_FALSE(k["error"].contains("parameter"));
    CHECK(std::string(default_code(404)) == "not_found");

    httplib::Response res;
    ApiError e = unavailable("busy", 7);
    send_error(res, e);
    CHECK(res.status == 503);
    CHECK(res.get_header_value("Retry-After") == "7");
    CHECK(nlohmann::json::parse(res.body)["error"]["code"] == "unavailable");
}
