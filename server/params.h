// Request validation (ids, query parameters) and the JSON error body every error response uses:
// {"error": {"code": "bad_parameter", "parameter": "n", "message": "..."}}.
#pragma once
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "server/httplib_fwd.h"

namespace motex::server {

// Thrown by handlers; turned into a JSON error response at the handler boundary.
class ApiError : public std::runtime_error {
public:
    ApiError(int status, std::string code, std::string message, std::string parameter = {})
        : std::runtime_error(message), status(status), code(std::move(code)), parameter(std::move(parameter)) {}
    int status;
    std::string code;        // bad_parameter, not_found, unauthorized, forbidden, conflict, too_large, ...
    std::string parameter;   // empty when not about one parameter
    int retry_after = 0;     // seconds, for 503
};

ApiError bad_parameter(const std::string& parameter, const std::string& message);
ApiError not_found(const std::string& what, const std::string& id);
ApiError unavailable(const std::string& message, int retry_after);

// [A-Za-z0-9._-], 1..128 bytes, no leading '.'.
bool valid_id(std::string_view id);
// Throws bad_parameter(parameter) unless valid_id.
void check_id(std::string_view id, const std::string& parameter);

// Strict decimal u64 (no sign, no spaces, no overflow).
std::optional<uint64_t> parse_u64(std::string_view s);
// Strict decimal integer / finite number.
std::optional<int64_t> parse_i64(std::string_view s);
std::optional<double> parse_number(std::string_view s);

// Query parameters. Empty-but-present counts as present.
std::optional<std::string> query(const httplib::Request& req, const std::string& name);
uint64_t query_u64(const httplib::Request& req, const std::string& name, uint64_t fallback);
int64_t query_int_range(const httplib::Request& req, const std::string& name, int64_t fallback, int64_t lo, int64_t hi);
double query_number_range(const httplib::Request& req, const std::string& name, double fallback, double lo, double hi);

std::string error_body(const std::string& code, const std::string& message, const std::string& parameter = {});
void send_error(httplib::Response& res, const ApiError& e);
void send_error(httplib::Response& res, int status, const std::string& code, const std::string& message,
                const std::string& parameter = {});
void send_json(httplib::Response& res, int status, const std::string& json);

// "not_found" for 404 etc.: the code used when a status has no more specific one.
const char* default_code(int status);

}   // namespace motex::server
