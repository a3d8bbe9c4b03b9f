// PUT /v1/textures/{id} (server/http_api.h): a .mtex goes straight into the library, a source
// animation (.glb, tar of .obj) is built by a job (server/upload_build.h). Auth and size are
// checked before the body is read.
#include <cstring>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/format/error.h"
#include "server/api_common.h"
#include "server/http_api.h"
#include "server/params.h"
#include "server/request_head.h"
#include "server/tar_reader.h"

using json = nlohmann::json;
using httplib::Request;
using httplib::Response;

namespace motex::server {

void HttpApi::put_texture(const Request& rq, Response& rs, const httplib::ContentReader& reader) {
    const size_t max_upload = d_.config.max_upload_bytes;
    std::string tid = rq.matches[1];
    try {
        require_auth(rq);
        check_id(tid, "id");
        if (rq.has_header("Content-Length")) {
            auto len = parse_u64(rq.get_header_value("Content-Length"));
            if (len && *len > max_upload)
                throw ApiError(413, "too_large",
                               "the upload is over the limit of " + std::to_string(max_upload) + " bytes");
        }
    } catch (const ApiError&) {
        // Rejected before reading: discard a moderate body so the client gets to read the
        // answer (closing on unread data resets the connection). Nothing is kept.
        auto len = parse_u64(rq.get_header_value("Content-Length"));
        if (len && *len <= (uint64_t(64) << 20) && *len <= max_upload + (uint64_t(64) << 20)) {
            uint64_t seen = 0;
            reader([&](const char*, size_t n) { return (seen += n) <= *len; });
        }
        rs.set_header("Connection", "close");
        throw;
    }
    std::vector<uint8_t> body;
    bool too_large = false;
    bool complete = reader([&](const char* data, size_t n) {
        if (body.size() + n > max_upload) {
            too_large = true;
            return false;
        }
        body.insert(body.end(), data, data + n);
        return true;
    });
    if (too_large || request_context().body_over_limit)
        throw ApiError(413, "too_large", "the upload is over the limit of " + std::to_string(max_upload) + " bytes");
    if (!complete) throw ApiError(400, "bad_request", "the upload was cut off");
    if (body.empty()) throw bad_parameter("body", "empty upload");

    if (body.size() >= 8 && std::memcmp(body.data(), "MOTEXTEX", 8) == 0) {
        bool existed = false;   // decided by the library's write lock: one of two racing PUTs creates
        std::shared_ptr<Entry> e;
        try {
            e = d_.library.put(tid, std::move(body), &existed);
        } catch (const InputError& ex) {
            throw ApiError(400, "bad_texture", std::string("not a valid .mtex: ") + ex.what(), "body");
        }
        d_.log("library: " + std::string(existed ? "replaced " : "added ") + tid + " version " + e->texture->version());
        json j = texture_summary(*e);
        j["replaced"] = existed;
        return send_json(rs, existed ? 200 : 201, dump(j));
    }

    // A source animation: build it in a job.
    const bool glb = body.size() >= 4 && std::memcmp(body.data(), "glTF", 4) == 0;
    const bool tar = !glb && is_tar(body);
    if (!glb && !tar)
        throw ApiError(415, "unsupported_media_type",
                       "the body must be a .mtex (MOTEXTEX), a .glb (glTF) or a tar of .obj frames");
    double fps = query_number_range(rq, "fps", 30, 0.1, 1000);
    std::shared_ptr<Job> job;
    try {
        job = uploads_.submit(tid, std::move(body), glb ? UploadKind::Glb : UploadKind::ObjTar, fps);
    } catch (const TarError& ex) {
        throw ApiError(400, "bad_archive", ex.what(), "body");
    }
    rs.set_header("Location", "/v1/jobs/" + job->id());
    send_json(rs, 202, dump(job->to_json()));
}

}   // namespace motex::server
