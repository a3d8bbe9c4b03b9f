// URLs of motexd endpoints: percent-encoding, parsing http://HOST[:PORT]/PATH?QUERY, and naming
// which endpoint a URL points at (cli/stream_client.h).
#include <algorithm>
#include <cctype>

#include "cli/stream_client.h"

namespace motex::client {

namespace {

std::string percent_decode(std::string_view s) {
    std::string out;
    out.reserve(s.size());
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(uint8_t(s[i + 1])) && std::isxdigit(uint8_t(s[i + 2]))) {
            out += char(std::stoi(std::string(s.substr(i + 1, 2)), nullptr, 16));
            i += 2;
        } else if (s[i] == '+') {
            out += ' ';
        } else {
            out += s[i];
        }
    }
    return out;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
    std::vector<std::string_view> out;
    size_t start = 0;
    for (;;) {
        size_t p = s.find(sep, start);
        out.push_back(s.substr(start, p == std::string_view::npos ? std::string_view::npos : p - start));
        if (p == std::string_view::npos) break;
        start = p + 1;
    }
    return out;
}

}   // namespace

// ---- URLs ---------------------------------------------------------------------------------

std::string percent_encode(std::string_view s) {
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (char ch : s) {
        uint8_t c = uint8_t(ch);
        if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
            out += char(c);
        } else {
            out += '%';
            out += hex[c >> 4];
            out += hex[c & 15];
        }
    }
    return out;
}

std::optional<std::string> Url::get(std::string_view key) const {
    for (auto& [k, v] : query)
        if (k == key) return v;
    return std::nullopt;
}

void Url::set(const std::string& key, const std::string& value) {
    for (auto& [k, v] : query)
        if (k == key) {
            v = value;
            return;
        }
    query.emplace_back(key, value);
}

void Url::erase(std::string_view key) {
    query.erase(std::remove_if(query.begin(), query.end(), [&](auto& kv) { return kv.first == key; }), query.end());
}

std::string Url::target() const {
    std::string t = path.empty() ? "/" : path;
    char sep = '?';
    for (auto& [k, v] : query) {
        t += sep;
        t += percent_encode(k);
        t += '=';
        t += percent_encode(v);
        sep = '&';
    }
    return t;
}

std::string Url::origin() const {
    bool v6 = host.find(':') != std::string::npos;
    return "http://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

Url parse_url(const std::string& text) {
    auto bad = [&](const std::string& why) { return UrlError("bad URL '" + text + "': " + why); };
    std::string_view s = text;
    auto scheme_end = s.find("://");
    if (scheme_end == std::string_view::npos)
        throw bad("expected http://HOST[:PORT]/PATH (e.g. http://127.0.0.1:8080/v1/textures/flag)");
    std::string scheme(s.substr(0, scheme_end));
    std::transform(scheme.begin(), scheme.end(), scheme.begin(), [](unsigned char c) { return std::tolower(c); });
    if (scheme == "https") throw bad("https is not supported (motexd speaks plain HTTP; terminate TLS in a proxy)");
    if (scheme != "http") throw bad("unsupported scheme '" + scheme + "' (only http)");
    s.remove_prefix(scheme_end + 3);
    if (auto frag = s.find('#'); frag != std::string_view::npos) s = s.substr(0, frag);
    size_t path_start = s.find_first_of("/?");
    std::string_view authority = s.substr(0, path_start);
    std::string_view rest = path_start == std::string_view::npos ? std::string_view{} : s.substr(path_start);
    if (authority.find('@') != std::string_view::npos) throw bad("user info (user@host) is not supported");
    Url u;
    std::string_view host = authority, port;
    if (!authority.empty() && authority[0] == '[') {
        auto close = authority.find(']');
        if (close == std::string_view::npos) throw bad("unclosed '[' in the host");
        host = authority.substr(1, close - 1);
        std::string_view after = authority.substr(close + 1);
        if (!after.empty()) {
            if (after[0] != ':') throw bad("junk after the IPv6 address");
            port = after.substr(1);
        }
    } else if (auto colon = authority.rfind(':'); colon != std::string_view::npos) {
        host = authority.substr(0, colon);
        port = authority.substr(colon + 1);
    }
    if (host.empty()) throw bad("no host");
    u.host = std::string(host);
    if (!port.empty()) {
        if (port.size() > 5 || !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }))
            throw bad("port '" + std::string(port) + "' is not a number");
        int p = std::stoi(std::string(port));
        if (p < 1 || p > 65535) throw bad("port " + std::string(port) + " is out of range");
        u.port = p;
    }
    auto q = rest.find('?');
    u.path = std::string(rest.substr(0, q));
    if (u.path.empty()) u.path = "/";
    if (q != std::string_view::npos) {
        for (auto part : split(rest.substr(q + 1), '&')) {
            if (part.empty()) continue;
            auto eq = part.find('=');
            std::string k = percent_decode(part.substr(0, eq));
            std::string v = eq == std::string_view::npos ? "" : percent_decode(part.substr(eq + 1));
            u.query.emplace_back(std::move(k), std::move(v));
        }
    }
    return u;
}

std::string with_endpoint(std::string path, std::string_view endpoint) {
    while (path.size() > 1 && path.back() == '/') path.pop_back();
    for (std::string_view last : {"/frames", "/stream"})
        if (path.size() >= last.size() && path.compare(path.size() - last.size(), last.size(), last) == 0) {
            path.resize(path.size() - last.size());
            break;
        }
    return path + "/" + std::string(endpoint);
}

Target classify(const Url& url) {
    Target t;
    std::string p = url.path;
    while (p.size() > 1 && p.back() == '/') p.pop_back();
    auto parts = split(p, '/');   // "", "v1", "textures", id, ...
    if (parts.size() >= 4 && parts[0].empty() && parts[1] == "v1") {
        std::string id = percent_decode(parts[3]);
        if (parts[2] == "textures") {
            t.texture = id;
            if (parts.size() == 4)
                t.kind = Endpoint::Texture;
            else if (parts.size() == 5 && parts[4] == "frames")
                t.kind = Endpoint::TextureFrames;
            else if (parts.size() == 5 && parts[4] == "stream")
                t.kind = Endpoint::TextureStream;
        } else if (parts[2] == "sessions") {
            t.session = id;
            if (parts.size() == 5 && parts[4] == "stream")
                t.kind = Endpoint::SessionStream;
            else if (parts.size() == 5 && parts[4] == "frames")
                t.kind = Endpoint::SessionFrames;
        }
    }
    return t;
}

}   // namespace motex::client
