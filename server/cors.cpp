#include "server/cors.h"

#include <algorithm>
#include <cctype>
#include <stdexcept>

namespace motex::server {

namespace {

std::string lower_trimmed(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    std::string out(s);
    for (auto& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

// An origin is scheme://host[:port] and nothing else (RFC 6454 serialization), which is what a
// browser sends in Origin; anything else in the list could never match, so it is a typo.
bool valid_origin(const std::string& o) {
    std::string_view rest;
    if (o.rfind("http://", 0) == 0)
        rest = std::string_view(o).substr(7);
    else if (o.rfind("https://", 0) == 0)
        rest = std::string_view(o).substr(8);
    else
        return false;
    if (rest.empty()) return false;
    return std::all_of(rest.begin(), rest.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == ':' || c == '[' ||
            c == ']' || c == '_';
    });
}

}   // namespace

CorsPolicy CorsPolicy::parse(std::string_view list) {
    CorsPolicy p;
    if (lower_trimmed(list).empty()) return p;
    size_t start = 0;
    for (;;) {
        size_t comma = list.find(',', start);
        std::string item = lower_trimmed(list.substr(start, comma == std::string_view::npos ? comma : comma - start));
        if (item.empty()) throw std::invalid_argument("empty entry in \"" + std::string(list) + "\"");
        if (item == "*") {
            p.any_ = true;
        } else {
            if (item.back() == '/') item.pop_back();   // "https://a.example/" is the same origin
            if (!valid_origin(item))
                throw std::invalid_argument("\"" + item + "\" is not an origin (scheme://host[:port], or *)");
            p.origins_.push_back(item);
        }
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return p;
}

bool CorsPolicy::allows(std::string_view origin) const {
    if (origin.empty()) return false;
    if (any_) return true;
    const std::string o = lower_trimmed(origin);
    return std::find(origins_.begin(), origins_.end(), o) != origins_.end();
}

CorsPolicy::Headers CorsPolicy::headers_for(std::string_view origin) const {
    Headers h;
    if (!enabled()) return h;
    // Vary on every answer once CORS is on: a shared cache must not hand one origin's answer
    // (with or without Allow-Origin) to another.
    h.emplace_back("Vary", "Origin");
    if (!allows(origin)) return h;
    // "*" lists answer "*": no credentials (cookies) are involved, the token travels in a header.
    h.emplace_back("Access-Control-Allow-Origin", any_ ? std::string("*") : std::string(origin));
    h.emplace_back("Access-Control-Expose-Headers", kExposeHeaders);
    h.emplace_back("Access-Control-Allow-Methods", kAllowMethods);
    h.emplace_back("Access-Control-Allow-Headers", kAllowHeaders);
    h.emplace_back("Access-Control-Max-Age", std::to_string(kMaxAgeSeconds));
    return h;
}

}   // namespace motex::server
