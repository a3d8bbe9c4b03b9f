// /v1/textures/*, /v1/library/reload and /v1/jobs/* (server/http_api.h).
#include <algorithm>
#include <cstring>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/runtime/cursor.h"
#include "core/format/error.h"
#include "core/io/gltf_weights_writer.h"
#include "server/api_common.h"
#include "server/frames_export.h"
#include "server/http_api.h"
#include "server/params.h"
#include "server/ranged_body.h"

using json = nlohmann::json;
using httplib::Request;
using httplib::Response;

namespace motex::server {

void HttpApi::list_textures(const Request&, Response& res) {
    json list = json::array();
    for (auto& e : d_.library.list()) list.push_back(texture_summary(*e));
    send_json(res, 200, dump({{"textures", list}}));
}

void HttpApi::get_texture(const Request& req, Response& res) {
    auto e = texture(req.matches[1]);
    const MotionTexture& t = *e->texture;
    json j = texture_summary(*e);
    j["name"] = t.name();
    j["metadata"] = t.metadata();
    json tr = json::array();
    for (const Transition& x : t.transitions())
        tr.push_back({{"from", x.from},
                      {"landing", x.landing},
                      {"steps", x.steps},
                      {"kind", to_string(x.kind)},
                      {"cost", x.cost}});
    j["transition_count"] = t.transitions().size();
    j["transitions"] = tr;
    uint32_t playable = 0;
    for (uint32_t f = 0; f < t.frame_count(); ++f) playable += t.playable(f) ? 1 : 0;
    j["playable_frames"] = playable;
    j["topology"] = "/v1/textures/" + e->id + "/topology";
    j["heatmap"] = "/v1/textures/" + e->id + "/heatmap.png";
    j["basis"] = basis_ref(*e).url;   // the source frames of encoding=weights, for this version
    send_json(res, 200, dump(j));
}

void HttpApi::get_topology(const Request& req, Response& res) {
    auto e = texture(req.matches[1]);
    auto bytes = e->texture->encoded_topology();
    res.set_header("X-Motex-Version", e->texture->version());
    res.set_header("ETag", "\"" + e->texture->version() + "\"");
    res.set_content(reinterpret_cast<const char*>(bytes.data()), bytes.size(), "application/octet-stream");
}

void HttpApi::get_heatmap(const Request& req, Response& res) {
    auto e = texture(req.matches[1]);
    auto png = e->heatmap_png();
    res.set_header("X-Motex-Version", e->texture->version());
    res.set_header("ETag", "\"" + e->texture->version() + "\"");
    res.set_header("Cache-Control", "max-age=3600");
    res.set_content(reinterpret_cast<const char*>(png->data()), png->size(), "image/png");
}

void HttpApi::texture_frames(const Request& req, Response& res) {
    auto e = texture(req.matches[1]);
    auto tex = e->texture;
    if (!req.has_param("n")) throw bad_parameter("n", "n (number of frames) is required");
    int64_t n = query_int_range(req, "n", 0, 1, d_.config.max_frames);
    const uint64_t seed = seed_param(req);
    std::string format = query(req, "format").value_or("stream");
    if (format != "stream" && format != "pc2" && format != "glb")
        throw bad_parameter("format", "format must be stream, pc2 or glb");
    const proto::FrameEncoding encoding = encoding_param(req, *e);
    if (encoding != proto::FrameEncoding::Draco && format != "stream")
        throw bad_parameter("encoding",
                            std::string("encoding=") + proto::to_string(encoding) + " is for format=stream only");
    auto cursor = cursor_param(req, *tex);
    auto player = make_player(tex, d_.morph_cache, cursor, seed);
    const Cursor start = player->cursor();

    res.set_header("X-Motex-Seed", std::to_string(start.seed));
    if (format != "stream") return texture_export(req, res, format, e, player, n);

    proto::Hello hello = stream_hello(*e, start, start.seed, tex->fps(), encoding);
    hello.count = n;
    frames_.frames(res, tex, start, n, hello, acquire_stream_slot());
}

// frames?format=pc2|glb: positions as a file, not a stream.
void HttpApi::texture_export(const Request&, Response& res, const std::string& format, std::shared_ptr<Entry> e,
                             std::shared_ptr<Player> player, int64_t n) {
    auto tex = e->texture;
    const Cursor start = player->cursor();
    // A glb holds the source frames once (float positions and int8 normals: 16 bytes per vertex
    // each) and <= 4 sparse weights per output frame (8 bytes each, plus key time and index),
    // and a glTF source's UVs and images once.
    uint64_t surface_bytes = tex->uv0().size() * 4;
    for (auto image : tex->material_images()) surface_bytes += image.size();
    const uint64_t glb_estimate = uint64_t(tex->frame_count()) * tex->vertex_count() * 16 +
        uint64_t(tex->triangles().size()) * 4 + uint64_t(n) * 52 + surface_bytes;
    if (format == "glb" && glb_estimate > d_.config.max_glb_bytes)
        throw ApiError(413, "too_large",
                       "a glb of " + std::to_string(n) + " frames would be about " + std::to_string(glb_estimate) +
                           " bytes, over --max-glb-bytes " + std::to_string(d_.config.max_glb_bytes) +
                           ": ask for fewer frames, or format=pc2 or stream",
                       "n");
    player->set_frame_data(false);   // the measuring pass needs only the end cursor
    auto slot = acquire_stream_slot();
    // The end cursor goes in the headers: play once to find it (no copies), then the body
    // plays again from the start as it is written.
    for (int64_t i = 0; i < n; ++i) player->next();
    const Cursor end = player->cursor();
    set_stream_headers(res, StreamHeaders::frames(encode_cursor(end), end.index, start.index, tex->version()));
    res.set_header("Content-Disposition", "attachment; filename=\"" + e->id + "." + format + "\"");
    if (format == "pc2")
        return set_pc2_body(res, tex, d_.morph_cache, start, uint32_t(n), d_.config.max_ranges, d_.writers, slot);
    // glb: the source frames as morph targets and the played frames as a weights animation
    // (core/io/gltf_weights_writer.h), built in memory, bounded by --max-glb-bytes.
    std::vector<FrameTerms> terms(static_cast<size_t>(n));
    Player replay(tex, d_.morph_cache, start);
    replay.set_frame_data(false);   // terms only: no morph synthesis
    for (auto& t : terms) t = replay.next().terms;
    GlbOptions options;
    options.name = e->id;
    std::shared_ptr<const std::vector<uint8_t>> bytes;
    try {
        bytes = std::make_shared<const std::vector<uint8_t>>(weights_glb(*tex, terms, options));
    } catch (const UsageError& err) {   // e.g. more source frames than three.js can draw as targets
        throw ApiError(422, "unsupported", std::string("format=glb: ") + err.what() + " (use format=pc2 or stream)",
                       "format");
    }
    set_ranged_body(
        res, bytes->size(), "model/gltf-binary",
        [bytes, slot](uint64_t off, uint64_t len, httplib::DataSink& sink) {
            return sink.write(reinterpret_cast<const char*>(bytes->data() + off), size_t(len));
        },
        d_.config.max_ranges);
}

void HttpApi::texture_stream(const Request& req, Response& res) {
    auto e = texture(req.matches[1]);
    auto tex = e->texture;
    double fps = query_number_range(req, "fps", std::clamp<double>(tex->fps(), d_.config.min_fps, d_.config.max_fps),
                                    d_.config.min_fps, d_.config.max_fps);
    const uint64_t seed = seed_param(req);
    const proto::FrameEncoding encoding = encoding_param(req, *e);
    const uint32_t batch = batch_param(req);
    auto cursor = cursor_param(req, *tex);
    auto player = make_player(tex, d_.morph_cache, cursor, seed);
    player->set_frame_data(encoding != proto::FrameEncoding::Weights);
    player->set_delta_frames(encoding == proto::FrameEncoding::Delta);
    const Cursor start = player->cursor();
    auto slot = acquire_stream_slot();
    // A pacer writes the rest of the stream and closes the socket when it ends: say so.
    if (d_.config.pacers > 0) res.set_header("Connection", "close");
    proto::Hello hello = stream_hello(*e, start, start.seed, fps, encoding);
    hello.batch = batch;
    frames_.live(res, player, e, hello, std::move(slot));
}

void HttpApi::delete_texture(const Request& req, Response& res) {
    require_auth(req);
    std::string id = req.matches[1];
    check_id(id, "id");
    if (!d_.library.remove(id)) throw not_found("texture", id);
    d_.log("library: removed " + id);
    send_json(res, 200, dump({{"deleted", id}}));
}

void HttpApi::reload(const Request& req, Response& res) {
    require_auth(req);
    auto r = d_.library.reload(ReloadTrigger::Api);
    d_.log("library: reload: " + std::to_string(r.loaded) + " loaded, " + std::to_string(r.removed) + " removed, " +
           std::to_string(r.failed) + " failed");
    send_json(res, 200,
              dump({{"loaded", r.loaded},
                    {"unchanged", r.unchanged},
                    {"removed", r.removed},
                    {"failed", r.failed},
                    {"textures", d_.library.size()}}));
}

void HttpApi::get_job(const Request& req, Response& res) {
    std::string id = req.matches[1];
    check_id(id, "id");
    std::optional<nlohmann::json> job;
    try {
        job = d_.jobs.lookup(id);   // this replica's, else the shared state of another's
    } catch (const JobFileError& e) {
        d_.log("jobs: the state file of " + id + " is unreadable: " + e.what());
        throw ApiError(500, "job_state_unreadable", "the shared state of job '" + id + "' is unreadable");
    }
    if (!job) throw not_found("job", id);
    send_json(res, 200, dump(*job));
}

}   // namespace motex::server
