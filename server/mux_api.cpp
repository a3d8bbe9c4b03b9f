// GET|POST /v1/textures/{id}/streams: a multiplexed live stream, K instances of one texture in
// one response (proto/STREAM.md "Multiplexed streams"). Each instance is a plan of its own (a
// player from a seed or a cursor, or a claimed session); the pacers write them together
// (server/pacer_stream.h), so the instance field of every message says whose it is.
#include <httplib.h>

#include "server/api_common.h"
#include "server/http_api.h"
#include "server/params.h"
#include "server/secure_random.h"

namespace motex::server {

using httplib::Request;
using httplib::Response;
using nlohmann::json;

namespace {

// One instance as asked: a seed, a cursor, a session, or nothing (a drawn seed).
struct InstanceSpec {
    std::optional<uint64_t> seed;
    std::optional<std::string> cursor;
    std::optional<std::string> session;
};

std::string instance_param(size_t i) { return "instances[" + std::to_string(i) + "]"; }

// The POST body's instances, checked field by field (the error names the instance).
std::vector<InstanceSpec> body_instances(const json& body, size_t max) {
    if (!body.contains("instances") || !body["instances"].is_array())
        throw bad_parameter("instances", "instances must be an array of {seed}, {cursor}, {session} or {}");
    const json& list = body["instances"];
    if (list.empty() || list.size() > max)
        throw bad_parameter("instances",
                            "instances must hold 1 to " + std::to_string(max) + " entries (--max-mux-instances)");
    std::vector<InstanceSpec> out;
    out.reserve(list.size());
    for (size_t i = 0; i < list.size(); ++i) {
        const json& item = list[i];
        const std::string name = instance_param(i);
        if (!item.is_object()) throw bad_parameter(name, name + " must be an object");
        InstanceSpec spec;
        size_t fields = 0;
        for (const auto& [key, value] : item.items()) {
            ++fields;
            if (key == "seed") {
                try {
                    spec.seed = json_u64(item, "seed", 0);
                } catch (const ApiError&) {
                    throw bad_parameter(
                        name, name + ".seed must be an unsigned 64-bit integer (a number or a decimal string)");
                }
            } else if ((key == "cursor" || key == "session") && value.is_string()) {
                (key == "cursor" ? spec.cursor : spec.session) = value.get<std::string>();
            } else {
                throw bad_parameter(name, name + ": unknown field or wrong type: " + key);
            }
        }
        if (fields > 1) throw bad_parameter(name, name + " must have at most one of seed, cursor, session");
        out.push_back(std::move(spec));
    }
    return out;
}

// GET ?instances=K[&seed=S]: instance i plays seed S + i, or a drawn seed each.
std::vector<InstanceSpec> query_instances(const httplib::Request& req, size_t max) {
    if (!req.has_param("instances"))
        throw bad_parameter("instances", "instances=K (1 to " + std::to_string(max) + ") is required");
    const auto k = size_t(query_int_range(req, "instances", 1, 1, int64_t(max)));
    std::vector<InstanceSpec> out(k);
    if (req.has_param("seed")) {
        const uint64_t seed = query_u64(req, "seed", 0);
        for (size_t i = 0; i < k; ++i) out[i].seed = seed + i;   // wraps mod 2^64, as documented
    }
    return out;
}

}   // namespace

void HttpApi::texture_mux(const Request& req, Response& res) {
    auto e = texture(req.matches[1]);
    auto tex = e->texture;
    if (d_.config.pacers == 0)
        throw ApiError(501, "not_implemented",
                       "multiplexed streams are written by the pacers: this motexd runs with --pacers 0");
    const size_t max = std::min<size_t>(d_.config.max_mux_instances, 65535);
    const bool post = req.method == "POST";
    const json body = post ? parse_body(req) : json::object();
    // Stream options: from the body (POST) or the query (GET); the same names and ranges.
    httplib::Request options;
    if (post) {
        for (const char* name : {"encoding", "fps", "batch"})
            if (body.contains(name)) {
                const json& v = body[name];
                options.params.emplace(name, v.is_string() ? v.get<std::string>() : v.dump());
            }
    }
    const httplib::Request& opt = post ? options : req;
    const double fps =
        query_number_range(opt, "fps", std::clamp<double>(tex->fps(), d_.config.min_fps, d_.config.max_fps),
                           d_.config.min_fps, d_.config.max_fps);
    const proto::FrameEncoding encoding = encoding_param(opt, *e);
    const uint32_t batch = batch_param(opt);
    const std::vector<InstanceSpec> specs = post ? body_instances(body, max) : query_instances(req, max);

    // Every instance is checked (and sessions claimed) before the slot is taken and a byte goes out.
    auto mux = std::make_shared<StreamPlan>();
    json instances = json::array();
    const bool frame_data = encoding != proto::FrameEncoding::Weights;
    const bool delta = encoding == proto::FrameEncoding::Delta;
    Cursor first{};
    for (size_t i = 0; i < specs.size(); ++i) {
        const InstanceSpec& spec = specs[i];
        auto lane = std::make_shared<StreamPlan>();
        Cursor start;
        if (spec.session) {
            auto s = session(*spec.session);
            if (s->entry != e)
                throw bad_parameter(instance_param(i),
                                    "session " + *spec.session + " plays " +
                                        (s->entry->id == e->id ? "another version of " : "texture ") + s->entry->id +
                                        ", not this stream's " + e->id);
            auto claim = std::make_shared<SessionClaim>(s);   // 409 if it streams elsewhere
            start = s->start_stream(delta, frame_data);
            Session* sp = &**claim;
            lane->next = [sp]() -> const PlayedFrame& { return sp->next(); };
            lane->cursor = [sp] { return sp->cursor(); };
            lane->stop_reason = [sp]() -> const char* { return sp->closed ? proto::kEndSessionClosed : nullptr; };
            lane->holds = claim;
        } else {
            std::optional<Cursor> cursor;
            if (spec.cursor) cursor = parse_cursor(*spec.cursor, *tex, instance_param(i));
            auto player = make_player(tex, d_.morph_cache, cursor, spec.seed ? *spec.seed : secure_random_u64());
            player->set_frame_data(frame_data);
            player->set_delta_frames(delta);
            start = player->cursor();
            lane->next = [player]() -> const PlayedFrame& { return player->next(); };
            lane->cursor = [player] { return player->cursor(); };
            lane->holds = player;
        }
        lane->fps = fps;
        lane->encoding = encoding;
        lane->frame_count = tex->frame_count();
        if (i == 0) first = start;
        json item = {{"instance", i},
                     {"seed", std::to_string(start.seed)},
                     {"start_index", start.index},
                     {"cursor", encode_cursor(start)}};
        if (spec.session) item["session"] = *spec.session;
        instances.push_back(std::move(item));
        mux->lanes.push_back(std::move(lane));
    }
    auto slot = acquire_stream_slot();   // one slot for the whole stream
    proto::Hello hello = stream_hello(*e, first, first.seed, fps, encoding);
    hello.batch = batch;
    json hello_json = hello.to_json();
    hello_json["mux"] = true;
    hello_json["instances"] = std::move(instances);
    res.set_header("Connection", "close");   // a pacer writes the rest and closes the socket
    frames_.live_mux(res, std::move(mux), e, hello, dump(hello_json), std::move(slot));
}

}   // namespace motex::server
