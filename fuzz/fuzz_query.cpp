// Query parsing as motexd does it: httplib's query-string parser fills Request::params, then
// server/params.h's strict parsers and range checks read n, seed, fps, cursor, encoding, and
// ids go through valid_id. Every rejection must be an ApiError (a 4xx), never anything else.
#include <httplib.h>

#include "server/params.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    httplib::Request req;
    httplib::detail::parse_query_text(text, req.params);
    using namespace motex::server;
    const auto expect_4xx = [](auto&& f) {
        try {
            f();
        } catch (const ApiError& e) {
            if (e.status < 400 || e.status > 499) __builtin_trap();
        }
    };
    expect_4xx([&] { (void)query_int_range(req, "n", 0, 1, 10000); });
    expect_4xx([&] { (void)query_u64(req, "seed", 0); });
    expect_4xx([&] { (void)query_number_range(req, "fps", 30, 0.1, 1000); });
    expect_4xx([&] {
        (void)query(req, "format");
        (void)query(req, "encoding");
        (void)query(req, "cursor");
    });
    expect_4xx([&] { check_id(text, "id"); });
    if (valid_id(text) !=
        (!text.empty() && text.size() <= 128 && text[0] != '.' &&
         text.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-") ==
             std::string::npos))
        __builtin_trap();
    // The strict number parsers agree with each other on plain digits.
    if (auto u = parse_u64(text); u && *u <= uint64_t(INT64_MAX)) {
        auto i = parse_i64(text);
        if (!i || uint64_t(*i) != *u) __builtin_trap();
    }
    return 0;
}
