// Cross-origin reads of the API (--cors-origins): which page origins may read /v1 responses,
// and the headers that tell a browser so. Pure logic; server/routes.cpp applies it before
// routing, so every /v1 answer (errors and streams included) carries the same headers.
//
// CORS only lets a browser *read* answers it could already request: it is not auth. Writes still
// need the bearer token; a preflight needs none, since it carries no credentials and changes
// nothing.
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace motex::server {

class CorsPolicy {
public:
    using Headers = std::vector<std::pair<std::string, std::string>>;

    // "" (no CORS headers at all, motexd's default), "*" (any origin), or a comma list of
    // origins ("https://a.example, http://127.0.0.1:8000"; "*" may be one of them).
    // Throws std::invalid_argument naming the bad entry (a path, no scheme, an empty item).
    static CorsPolicy parse(std::string_view list);

    bool enabled() const { return any_ || !origins_.empty(); }
    bool allows(std::string_view origin) const;

    // Headers for a /v1 response to a request from `origin` (its Origin field, maybe empty):
    // nothing when CORS is off; only `Vary: Origin` when the request has no Origin or an
    // unlisted one; else Allow-Origin and the Allow-*, Expose and Max-Age fields (the same on
    // preflights and on reads, so one function serves both).
    Headers headers_for(std::string_view origin) const;

    // What the Access-Control-* fields say, so the tests and docs have one source.
    static constexpr const char* kAllowMethods = "GET, HEAD, POST, PUT, DELETE, OPTIONS";
    static constexpr const char* kAllowHeaders = "Authorization, Content-Type, Range, If-None-Match";
    static constexpr const char* kExposeHeaders =
        "X-Motex-Seed, X-Motex-Version, X-Motex-Cursor, X-Motex-Next-Index, X-Motex-Start-Index, "
        "X-Request-Id, ETag, Location, Retry-After, Content-Range, Accept-Ranges, Content-Length";
    static constexpr int kMaxAgeSeconds = 600;

private:
    bool any_ = false;
    std::vector<std::string> origins_;   // lower-cased, no trailing '/'
};

}   // namespace motex::server
