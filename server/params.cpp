#include "server/params.h"
#include "server/request_id.h"

#include <charconv>
#include <cmath>
#include <type_traits>
#include <httplib.h>
#include <nlohmann/json.hpp>

namespace motex::server {

ApiError bad_parameter(const std::string& parameter, const std::string& message) {
    return ApiError(400, "bad_parameter", message, parameter);
}

ApiError not_found(const std::string& what, const std::string& id) {
    return ApiError(404, "not_found", "no " + what + " '" + id + "'");
}

ApiError unavailable(const std::string& message, int retry_after) {
    ApiError e(503, "unavailable", message);
    e.retry_after = retry_after;
    return e;
}

bool valid_id(std::string_view id) {
    if (id.empty() || id.size() > 128 || id.front() == '.') return false;
    for (char c : id) {
        bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
            c == '-';
        if (!ok) return false;
    }
    return true;
}

void check_id(std::string_view id, const std::string& parameter) {
    if (!valid_id(id))
        throw bad_parameter(parameter,
                            parameter + " must be 1-128 characters of [A-Za-z0-9._-], not starting with '.'");
}

namespace {

// The value of all of `s` (from_chars: no overflow, no trailing bytes).
template <class T>
std::optional<T> whole(std::string_view s) {
    T v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
    return v;
}

// Decimal digits only (a leading '-' for a signed T), at most 20 bytes.
template <class T>
std::optional<T> parse_integer(std::string_view s) {
    if (s.empty() || s.size() > 20) return std::nullopt;
    const size_t sign = std::is_signed_v<T> && s[0] == '-' ? 1 : 0;
    if (sign == s.size()) return std::nullopt;
    for (char c : s.substr(sign))
        if (c < '0' || c > '9') return std::nullopt;
    return whole<T>(s);
}

}   // namespace

std::optional<uint64_t> parse_u64(std::string_view s) { return parse_integer<uint64_t>(s); }

std::optional<int64_t> parse_i64(std::string_view s) { return parse_integer<int64_t>(s); }

std::optional<double> parse_number(std::string_view s) {
    if (s.empty() || s.size() > 32) return std::nullopt;
    for (char c : s)
        if (!((c >= '0' && c <= '9') || c == '.' || c == '-' || c == 'e' || c == 'E' || c == '+')) return std::nullopt;
    const auto v = whole<double>(s);
    if (!v || !std::isfinite(*v)) return std::nullopt;
    return v;
}

std::optional<std::string> query(const httplib::Request& req, const std::string& name) {
    if (!req.has_param(name)) return std::nullopt;
    return req.get_param_value(name);
}

uint64_t query_u64(const httplib::Request& req, const std::string& name, uint64_t fallback) {
    auto v = query(req, name);
    if (!v) return fallback;
    auto n = parse_u64(*v);
    if (!n) throw bad_parameter(name, name + " must be an unsigned 64-bit decimal integer");
    return *n;
}

int64_t query_int_range(const httplib::Request& req, const std::string& name, int64_t fallback, int64_t lo,
                        int64_t hi) {
    auto v = query(req, name);
    if (!v) return fallback;
    auto n = parse_i64(*v);
    if (!n || *n < lo || *n > hi)
        throw bad_parameter(name,
                            name + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return *n;
}

static std::string fmt_num(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

double query_number_range(const httplib::Request& req, const std::string& name, double fallback, double lo, double hi) {
    auto v = query(req, name);
    if (!v) return fallback;
    auto n = parse_number(*v);
    if (!n || *n < lo || *n > hi)
        throw bad_parameter(name, name + " must be a number in [" + fmt_num(lo) + ", " + fmt_num(hi) + "]");
    return *n;
}

std::string error_body(const std::string& code, const std::string& message, const std::string& parameter) {
    nlohmann::json e = {{"code", code}, {"message", message}};
    if (!parameter.empty()) e["parameter"] = parameter;
    if (!current_request_id().empty()) e["request_id"] = current_request_id();
    return nlohmann::json{{"error", e}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void send_json(httplib::Response& res, int status, const std::string& json) {
    res.status = status;
    res.set_content(json, "application/json");
}

void send_error(httplib::Response& res, int status, const std::string& code, const std::string& message,
                const std::string& parameter) {
    send_json(res, status, error_body(code, message, parameter));
}

void send_error(httplib::Response& res, const ApiError& e) {
    if (e.retry_after > 0) res.set_header("Retry-After", std::to_string(e.retry_after));
    if (e.status == 401) res.set_header("WWW-Authenticate", "Bearer realm=\"motexd\"");
    send_error(res, e.status, e.code, e.what(), e.parameter);
}

const char* default_code(int status) {
    switch (status) {
        case 400: return "bad_request";
        case 401: return "unauthorized";
        case 403: return "forbidden";
        case 404: return "not_found";
        case 405: return "method_not_allowed";
        case 409: return "conflict";
        case 413: return "too_large";
        case 414: return "uri_too_long";
        case 415: return "unsupported_media_type";
        case 416: return "range_not_satisfiable";
        case 503: return "unavailable";
        default: return status >= 500 ? "internal" : "error";
    }
}

}   // namespace motex::server
