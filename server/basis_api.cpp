// GET /v1/textures/{id}/basis[?version=V][&precision=stored|exact] (server/http_api.h): every
// source frame in the stream format, for clients of encoding=weights. Immutable per version:
// a strong ETag, a year of caching on versioned URLs, 304 on If-None-Match, Range support.
#include <httplib.h>

#include "proto/hello.h"
#include "server/api_common.h"
#include "server/basis_body.h"
#include "server/http_api.h"
#include "server/params.h"
#include "server/ranged_body.h"

using httplib::Request;
using httplib::Response;

namespace motex::server {

namespace {

// If-None-Match (RFC 9110 §13.1.2): "*" or a list of entity tags, compared weakly.
bool none_match(std::string_view header, std::string_view etag) {
    auto trim = [](std::string_view s) {
        while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
        while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
        return s;
    };
    while (!header.empty()) {
        const size_t comma = header.find(',');
        std::string_view tag = trim(header.substr(0, comma));
        header = comma == std::string_view::npos ? std::string_view{} : header.substr(comma + 1);
        if (tag == "*") return true;
        if (tag.substr(0, 2) == "W/") tag.remove_prefix(2);
        if (tag == etag) return true;
    }
    return false;
}

}   // namespace

void HttpApi::get_basis(const Request& req, Response& res) {
    auto e = texture(req.matches[1]);
    auto tex = e->texture;
    const std::string precision = query(req, "precision").value_or("stored");
    if (precision != "stored" && precision != "exact")
        throw bad_parameter("precision",
                            "precision must be stored (the texture's Draco frames) or exact (lossless float32)");
    const bool exact = precision == "exact";
    const auto version = query(req, "version");
    if (version && *version != tex->version())
        throw ApiError(404, "version_not_found",
                       "texture '" + e->id + "' is served at version " + tex->version() + ", not " + *version +
                           ": reconnect the stream for the current version's basis",
                       "version");
    const std::string etag = "\"" + tex->version() + (exact ? "-exact" : "") + "\"";
    res.set_header("ETag", etag);
    res.set_header("X-Motex-Version", tex->version());
    // Only a URL that names the version may be cached for good: the bare one changes with uploads.
    res.set_header("Cache-Control", version ? "public, max-age=31536000, immutable" : "no-cache");
    if (req.has_header("If-None-Match") && none_match(req.get_header_value("If-None-Match"), etag)) {
        res.status = 304;
        return;
    }

    proto::Hello h;
    h.texture = e->id;
    h.version = tex->version();
    h.frames = tex->frame_count();
    h.vertices = tex->vertex_count();
    h.texture_fps = tex->fps();
    h.fps = tex->fps();
    h.count = tex->frame_count();
    h.basis_stream = true;
    h.precision = precision;
    std::shared_ptr<BasisBody> body;
    if (exact) {
        auto basis = e->exact_basis();
        body = std::make_shared<BasisBody>(
            h.dump(), tex->frame_count(),
            [b = basis.get()](uint32_t f) { return std::span<const uint8_t>(b->frames[f]); }, basis);
    } else {
        body = std::make_shared<BasisBody>(
            h.dump(), tex->frame_count(), [t = tex.get()](uint32_t f) { return t->encoded_frame(f); }, tex);
    }
    set_ranged_body(
        res, body->size(), proto::kContentType,
        [this, body](uint64_t offset, uint64_t length, httplib::DataSink& sink) {
            return body->write(offset, length, [&](const uint8_t* p, size_t n) {
                if (!sink.write(reinterpret_cast<const char*>(p), n)) return false;
                d_.metrics.sent_bytes += n;
                return true;
            });
        },
        d_.config.max_ranges);
}

}   // namespace motex::server
