// /v1/sessions/* (server/http_api.h): server-side players that clients step, stream and steer.
#include <algorithm>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/runtime/cursor.h"
#include "core/format/error.h"
#include "server/api_common.h"
#include "server/http_api.h"
#include "server/params.h"
#include "server/secure_random.h"

using json = nlohmann::json;
using httplib::Request;
using httplib::Response;

namespace motex::server {

namespace {

json session_json(const Session& s) {
    const Cursor c = s.cursor();
    return {{"session", s.id},
            {"texture", s.entry->id},
            {"version", s.entry->texture->version()},
            {"seed", std::to_string(s.seed)},
            {"index", c.index},
            {"cursor", encode_cursor(c)},
            {"streaming", s.streaming.load()}};
}

}   // namespace

std::shared_ptr<Session> HttpApi::session(const std::string& id) const {
    check_id(id, "session");
    auto s = d_.sessions.get(id);
    if (!s) throw not_found("session", id);
    if (s->entry->removed) {
        d_.sessions.remove(id);
        throw ApiError(
            410, "gone",
            "session '" + id + "' played texture '" + s->entry->id + "', which was deleted; the session is closed");
    }
    return s;
}

void HttpApi::create_session(const Request& req, Response& res) {
    json body = parse_body(req);
    if (!body.contains("texture") || !body["texture"].is_string())
        throw bad_parameter("texture", "texture (a texture id) is required");
    std::string id = body["texture"].get<std::string>();
    check_id(id, "texture");
    auto e = d_.library.get(id);
    if (!e) throw not_found("texture", id);
    const bool has_seed = body.contains("seed") && !body["seed"].is_null();
    const uint64_t seed = has_seed ? json_u64(body, "seed", 0) : secure_random_u64();   // see seed_param
    std::optional<Cursor> cursor;
    if (body.contains("cursor") && !body["cursor"].is_null()) {
        if (!body["cursor"].is_string()) throw bad_parameter("cursor", "cursor must be a string");
        try {
            cursor = decode_cursor(body["cursor"].get<std::string>());
        } catch (const CursorError& ex) {
            throw bad_parameter("cursor", std::string("not a valid cursor: ") + ex.what());
        }
        if (cursor->texture != e->texture->version_id())
            throw bad_parameter("cursor", "the cursor is for another version of this texture");
    }
    std::shared_ptr<Session> s;
    try {
        s = d_.sessions.create(e, d_.morph_cache, seed, cursor ? &*cursor : nullptr, req.remote_addr);
    } catch (const CursorError& ex) {
        throw bad_parameter("cursor", std::string("the cursor does not fit this texture: ") + ex.what());
    }
    res.set_header("Location", "/v1/sessions/" + s->id);
    res.set_header("X-Motex-Seed", std::to_string(s->seed));
    send_json(res, 201, dump(session_json(*s)));
}

void HttpApi::get_session(const Request& req, Response& res) {
    auto s = session(req.matches[1]);
    send_json(res, 200, dump(session_json(*s)));
}

void HttpApi::session_frames(const Request& req, Response& res) {
    auto s = session(req.matches[1]);
    if (!req.has_param("n")) throw bad_parameter("n", "n (number of frames) is required");
    int64_t n = query_int_range(req, "n", 0, 1, d_.config.max_frames);
    const proto::FrameEncoding encoding = encoding_param(req, *s->entry);
    auto slot = acquire_stream_slot();
    Cursor start;
    {
        SessionClaim claim(s);   // 409 while a live stream has it
        start = s->advance(n).first;
    }
    auto tex = s->entry->texture;
    proto::Hello hello = stream_hello(*s->entry, start, start.seed, tex->fps(), encoding);
    hello.session = s->id;
    hello.count = n;
    res.set_header("X-Motex-Seed", std::to_string(s->seed));
    frames_.frames(res, tex, start, n, hello, std::move(slot));
}

void HttpApi::session_stream(const Request& req, Response& res) {
    auto s = session(req.matches[1]);
    auto tex = s->entry->texture;
    double fps = query_number_range(req, "fps", std::clamp<double>(tex->fps(), d_.config.min_fps, d_.config.max_fps),
                                    d_.config.min_fps, d_.config.max_fps);
    const proto::FrameEncoding encoding = encoding_param(req, *s->entry);
    const uint32_t batch = batch_param(req);
    auto claim = std::make_shared<SessionClaim>(s);   // 409 if already streamed
    auto slot = acquire_stream_slot();
    const Cursor start =
        s->start_stream(encoding == proto::FrameEncoding::Delta, encoding != proto::FrameEncoding::Weights);
    proto::Hello hello = stream_hello(*s->entry, start, s->seed, fps, encoding);
    hello.session = s->id;
    hello.batch = batch;
    if (d_.config.pacers > 0) res.set_header("Connection", "close");   // a pacer closes it at the END
    frames_.live(res, std::move(claim), start, hello, std::move(slot));
}

void HttpApi::session_transition(const Request& req, Response& res) {
    auto s = session(req.matches[1]);
    json body = parse_body(req);
    if (!body.contains("to") || !body["to"].is_number_integer())
        throw bad_parameter("to", "to (a source frame number) is required");
    int64_t to = body["to"].get<int64_t>();
    uint32_t frames = s->entry->texture->frame_count();
    if (to < 0 || to >= int64_t(frames))
        throw bad_parameter("to", "to must be a source frame in [0, " + std::to_string(frames) + ")");
    try {
        s->request_transition(uint32_t(to));
    } catch (const UsageError& e) {
        throw bad_parameter("to", e.what());
    }
    json j = session_json(*s);
    j["to"] = to;
    send_json(res, 202, dump(j));
}

void HttpApi::delete_session(const Request& req, Response& res) {
    std::string id = req.matches[1];
    check_id(id, "session");
    if (!d_.sessions.remove(id)) throw not_found("session", id);
    send_json(res, 200, dump({{"deleted", id}}));
}

}   // namespace motex::server
