#include "server/api_common.h"

#include <algorithm>
#include <cmath>
#include <httplib.h>

#include "server/params.h"
#include "server/secure_random.h"

using json = nlohmann::json;

namespace motex::server {

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

json texture_summary(const Entry& e) {
    const MotionTexture& t = *e.texture;
    return {{"id", e.id},
            {"frames", t.frame_count()},
            {"vertices", t.vertex_count()},
            {"fps", t.fps()},
            {"transitions", t.transitions().size()},
            {"version", t.version()},
            {"bytes", t.size_bytes()},
            {"encodings",
             t.has_grid() ? json{proto::kEncodingDraco, proto::kEncodingDelta, proto::kEncodingWeights}
                          : json{proto::kEncodingDraco, proto::kEncodingWeights}}};
}

proto::FrameEncoding encoding_param(const httplib::Request& req, const Entry& e) {
    const std::string v = query(req, "encoding").value_or(proto::kEncodingDraco);
    const auto enc = proto::parse_encoding(v);
    if (!enc) throw bad_parameter("encoding", "encoding must be draco, delta or weights");
    if (*enc != proto::FrameEncoding::Delta) return *enc;
    if (!e.texture->has_grid())
        throw bad_parameter("encoding",
                            "texture " + e.id +
                                " has no delta frames (built with --grid-error 0 or by an older motex): "
                                "rebuild it to stream encoding=delta");
    return *enc;
}

std::optional<Cursor> cursor_param(const httplib::Request& req, const MotionTexture& tex) {
    auto text = query(req, "cursor");
    if (!text) return std::nullopt;
    return parse_cursor(*text, tex, "cursor");
}

Cursor parse_cursor(const std::string& text, const MotionTexture& tex, const std::string& param) {
    Cursor c;
    try {
        c = decode_cursor(text);
    } catch (const CursorError& e) {
        throw bad_parameter(param, std::string("not a valid cursor: ") + e.what());
    }
    if (c.texture != tex.version_id())
        throw bad_parameter(param, "the cursor is for another version of this texture (now " + tex.version() + ")");
    return c;
}

uint64_t seed_param(const httplib::Request& req) {
    return req.has_param("seed") ? query_u64(req, "seed", 0) : secure_random_u64();
}

std::shared_ptr<Player> make_player(std::shared_ptr<const MotionTexture> tex, std::shared_ptr<MorphCache> cache,
                                    const std::optional<Cursor>& cursor, uint64_t seed) {
    try {
        if (cursor) return std::make_shared<Player>(std::move(tex), std::move(cache), *cursor);
        return std::make_shared<Player>(std::move(tex), std::move(cache), seed);
    } catch (const CursorError& e) {
        throw bad_parameter("cursor", std::string("the cursor does not fit this texture: ") + e.what());
    }
}

uint32_t frames_per_second(double fps) { return uint32_t(std::max(1.0, std::floor(fps))); }

json parse_body(const httplib::Request& req) {
    if (req.body.empty()) return json::object();
    try {
        json j = json::parse(req.body);
        if (!j.is_object()) throw bad_parameter("body", "the body must be a JSON object");
        return j;
    } catch (const json::exception& e) {
        throw bad_parameter("body", std::string("the body is not valid JSON: ") + e.what());
    }
}

uint64_t json_u64(const json& j, const std::string& name, uint64_t fallback) {
    if (!j.contains(name) || j[name].is_null()) return fallback;
    const json& v = j[name];
    if (v.is_number_unsigned()) return v.get<uint64_t>();
    if (v.is_string()) {
        if (auto n = parse_u64(v.get<std::string>())) return *n;
    }
    throw bad_parameter(name, name + " must be an unsigned 64-bit integer (a number or a decimal string)");
}

proto::BasisRef basis_ref(const Entry& e) {
    const MotionTexture& tex = *e.texture;
    return {"/v1/textures/" + e.id + "/basis?version=" + tex.version(), tex.version(), tex.frame_count()};
}

uint32_t batch_param(const httplib::Request& req) { return uint32_t(query_int_range(req, "batch", 1, 1, kMaxBatch)); }

proto::Hello stream_hello(const Entry& e, const Cursor& start, uint64_t seed, double fps,
                          proto::FrameEncoding encoding) {
    const MotionTexture& tex = *e.texture;
    proto::Hello h;
    h.texture = e.id;
    h.version = tex.version();
    h.frames = tex.frame_count();
    h.vertices = tex.vertex_count();
    h.texture_fps = tex.fps();
    h.fps = fps;
    h.seed = seed;
    h.start_index = start.index;
    h.encoding = proto::to_string(encoding);
    if (encoding == proto::FrameEncoding::Delta) h.grid = tex.grid();
    if (encoding == proto::FrameEncoding::Weights) h.basis = basis_ref(e);
    return h;
}

}   // namespace motex::server
