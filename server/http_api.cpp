#include "server/http_api.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "core/build.h"
#include "core/cursor.h"
#include "core/error.h"
#include "core/io/gltf_morph.h"
#include "core/io/load_animation.h"
#include "core/io/pc2.h"
#include "core/player.h"
#include "proto/stream.h"
#include "server/frames_export.h"
#include "server/params.h"
#include "server/ranged_body.h"
#include "server/request_head.h"
#include "server/request_id.h"
#include "server/secure_random.h"
#include "server/static_files.h"
#include "server/tar_reader.h"
#include "server/token_compare.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using httplib::Request;
using httplib::Response;

namespace motex::server {

namespace {

using clock_type = std::chrono::steady_clock;

struct RequestInfo {
    clock_type::time_point start;
    std::string& id = current_request_id();
};
RequestInfo& request_info() {
    static thread_local RequestInfo info;
    return info;
}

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
            {"encodings", t.has_grid() ? json{proto::kEncodingDraco, proto::kEncodingDelta} : json{proto::kEncodingDraco}}};
}

// encoding=draco (default) | delta. Delta frames need a texture built with a grid.
bool delta_param(const httplib::Request& req, const Entry& e) {
    const std::string v = query(req, "encoding").value_or(proto::kEncodingDraco);
    if (v == proto::kEncodingDraco) return false;
    if (v != proto::kEncodingDelta) throw bad_parameter("encoding", "encoding must be draco or delta");
    if (!e.texture->has_grid())
        throw bad_parameter("encoding", "texture " + e.id +
                                            " has no delta frames (built with --grid-error 0 or by an older motex): "
                                            "rebuild it to stream encoding=delta");
    return true;
}

// HELLO fields that say how FRAME payloads are encoded.
void add_encoding(json& hello, bool delta, const MotionTexture& tex) {
    hello["encoding"] = delta ? proto::kEncodingDelta : proto::kEncodingDraco;
    if (delta) hello["grid"] = tex.grid().to_json();
}

// cursor= parameter → Cursor checked against the texture version.
std::optional<Cursor> cursor_param(const Request& req, const MotionTexture& tex) {
    auto text = query(req, "cursor");
    if (!text) return std::nullopt;
    Cursor c;
    try {
        c = decode_cursor(*text);
    } catch (const CursorError& e) {
        throw bad_parameter("cursor", std::string("not a valid cursor: ") + e.what());
    }
    if (c.texture != tex.version_id())
        throw bad_parameter("cursor", "the cursor is for another version of this texture (now " + tex.version() + ")");
    return c;
}

std::unique_ptr<Player> make_player(std::shared_ptr<const MotionTexture> tex, std::shared_ptr<MorphCache> cache,
                                    const std::optional<Cursor>& cursor, uint64_t seed) {
    try {
        if (cursor) return std::make_unique<Player>(std::move(tex), std::move(cache), *cursor);
        return std::make_unique<Player>(std::move(tex), std::move(cache), seed);
    } catch (const CursorError& e) {
        throw bad_parameter("cursor", std::string("the cursor does not fit this texture: ") + e.what());
    }
}

// seed= parameter; without one, a seed from the kernel's CSPRNG (reported in HELLO and
// X-Motex-Seed, so the run can be replayed), so clients that omit it play different sequences.
uint64_t seed_param(const Request& req) {
    return req.has_param("seed") ? query_u64(req, "seed", 0) : secure_random_u64();
}

uint32_t frames_per_second(double fps) { return uint32_t(std::max(1.0, std::floor(fps))); }

json parse_body(const Request& req) {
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

const char* kNoViewerPage =
    "<!doctype html><html><head><meta charset=\"utf-8\"><title>motexd</title></head><body>"
    "<h1>motexd</h1><p>The web viewer is not built. Build <code>web/dist</code> (or pass "
    "<code>--web-root</code>) to get it here.</p><p>API: <a href=\"/v1/textures\">/v1/textures</a>, "
    "<a href=\"/metrics\">/metrics</a>, <a href=\"/healthz\">/healthz</a>.</p></body></html>\n";

}  // namespace

fs::path find_web_root(const std::string& flag) {
    auto ok = [](const fs::path& p) {
        std::error_code ec;
        return !p.empty() && fs::exists(p / "index.html", ec);
    };
    if (!flag.empty()) return ok(flag) ? fs::path(flag) : fs::path();
#ifdef MOTEX_WEB_ROOT
    if (ok(MOTEX_WEB_ROOT)) return MOTEX_WEB_ROOT;
#endif
    std::error_code ec;
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        fs::path p = exe.parent_path() / ".." / "web" / "dist";
        if (ok(p)) return fs::weakly_canonical(p, ec);
        p = exe.parent_path() / ".." / ".." / "web" / "dist";   // build-dir/server/motexd
        if (ok(p)) return fs::weakly_canonical(p, ec);
    }
    fs::path src = fs::path(__FILE__).parent_path().parent_path() / "web" / "dist";
    if (ok(src)) return src;
    return {};
}

HttpApi::HttpApi(Deps deps) : d_(std::move(deps)) {
    size_t t = d_.config.threads;
    size_t cap = t > 128 ? t - 64 : std::max<size_t>(1, t / 2);
    stream_limit_ = std::min(d_.config.max_streams, cap);
}

HttpApi::Handler HttpApi::wrap(Handler h) {
    return [this, h = std::move(h)](const Request& req, Response& res) {
        try {
            h(req, res);
        } catch (const ApiError& e) {
            send_error(res, e);
        } catch (const CursorError& e) {
            send_error(res, 400, "bad_parameter", std::string("bad cursor: ") + e.what(), "cursor");
        } catch (const UsageError& e) {
            send_error(res, 400, "bad_request", e.what());
        } catch (const InputError& e) {
            send_error(res, 400, "bad_input", e.what());
        } catch (const std::exception& e) {
            d_.log("req=" + request_info().id + " internal error: " + e.what());
            send_error(res, 500, "internal", std::string("internal error: ") + e.what());
        } catch (...) {
            d_.log("req=" + request_info().id + " internal error: unknown exception");
            send_error(res, 500, "internal", "internal error");
        }
    };
}

void HttpApi::require_auth(const Request& req) const {
    if (!d_.token) throw ApiError(403, "forbidden", "writes are disabled (motexd was started without --token-file)");
    std::string h = req.get_header_value("Authorization");
    const std::string prefix = "Bearer ";
    if (h.empty()) throw ApiError(401, "unauthorized", "missing Authorization: Bearer <token>");
    if (h.compare(0, prefix.size(), prefix) != 0 || !token_equal(h.substr(prefix.size()), *d_.token))
        throw ApiError(401, "unauthorized", "invalid token");
}

std::shared_ptr<Entry> HttpApi::texture(const std::string& id) const {
    check_id(id, "id");
    auto e = d_.library.get(id);
    if (!e) throw not_found("texture", id);
    return e;
}

std::shared_ptr<Session> HttpApi::session(const std::string& id) const {
    check_id(id, "session");
    auto s = d_.sessions.get(id);
    if (!s) throw not_found("session", id);
    if (s->entry->removed) {
        d_.sessions.remove(id);
        throw ApiError(410, "gone", "session '" + id + "' played texture '" + s->entry->id +
                                        "', which was deleted; the session is closed");
    }
    return s;
}

std::shared_ptr<StreamSlot> HttpApi::acquire_stream_slot() {
    if (d_.shutdown.stopping()) throw unavailable("motexd is shutting down", d_.config.retry_after);
    if (size_t(++d_.metrics.streams_active) > stream_limit_) {
        --d_.metrics.streams_active;
        throw unavailable("too many concurrent streams (" + std::to_string(stream_limit_) + ")", d_.config.retry_after);
    }
    return std::make_shared<StreamSlot>(d_.metrics);
}

// ---- textures -----------------------------------------------------------------------------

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
        tr.push_back({{"from", x.from}, {"landing", x.landing}, {"steps", x.steps}, {"kind", to_string(x.kind)},
                      {"cost", x.cost}});
    j["transition_count"] = t.transitions().size();
    j["transitions"] = tr;
    uint32_t playable = 0;
    for (uint32_t f = 0; f < t.frame_count(); ++f) playable += t.playable(f) ? 1 : 0;
    j["playable_frames"] = playable;
    j["topology"] = "/v1/textures/" + e->id + "/topology";
    j["heatmap"] = "/v1/textures/" + e->id + "/heatmap.png";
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
    const bool delta = delta_param(req, *e);
    if (delta && format != "stream") throw bad_parameter("encoding", "encoding=delta is for format=stream only");
    auto cursor = cursor_param(req, *tex);
    auto player = make_player(tex, d_.morph_cache, cursor, seed);
    const Cursor start = player->cursor();

    res.set_header("X-Motex-Seed", std::to_string(start.seed));
    if (format != "stream") {
        const uint64_t position_bytes = uint64_t(tex->vertex_count()) * 12 * uint64_t(n);
        if (format == "glb" && position_bytes > d_.config.max_glb_bytes)
            throw ApiError(413, "too_large",
                           "a glb of " + std::to_string(n) + " frames would hold " + std::to_string(position_bytes) +
                               " bytes of positions, over --max-glb-bytes " + std::to_string(d_.config.max_glb_bytes) +
                               ": ask for fewer frames, or format=pc2 or stream",
                           "n");
        auto slot = acquire_stream_slot();
        // The end cursor goes in the headers: play once to find it (no copies), then the body
        // plays again from the start as it is written.
        for (int64_t i = 0; i < n; ++i) player->next();
        const Cursor end = player->cursor();
        res.set_header("X-Motex-Cursor", encode_cursor(end));
        res.set_header("X-Motex-Next-Index", std::to_string(end.index));
        res.set_header("X-Motex-Start-Index", std::to_string(start.index));
        res.set_header("X-Motex-Version", tex->version());
        res.set_header("Content-Disposition", "attachment; filename=\"" + e->id + "." + format + "\"");
        if (format == "pc2")
            return set_pc2_body(res, tex, d_.morph_cache, start, uint32_t(n), d_.config.max_ranges, d_.writers, slot);
        // glb: built in memory, bounded by --max-glb-bytes.
        MeshSequence seq;
        seq.vertex_count = tex->vertex_count();
        seq.frame_count = uint32_t(n);
        seq.fps = tex->fps();
        seq.name = e->id;
        seq.triangles.assign(tex->triangles().begin(), tex->triangles().end());
        const size_t per = size_t(tex->vertex_count()) * 3;
        seq.positions.resize(per * size_t(n));
        Player replay(tex, d_.morph_cache, start);
        for (int64_t i = 0; i < n; ++i)
            std::memcpy(seq.positions.data() + per * size_t(i), replay.next().positions, per * sizeof(float));
        auto bytes = std::make_shared<const std::vector<uint8_t>>(glb_bytes(seq));
        seq = MeshSequence();
        return set_ranged_body(res, bytes->size(), "model/gltf-binary",
                               [bytes, slot](uint64_t off, uint64_t len, httplib::DataSink& sink) {
                                   return sink.write(reinterpret_cast<const char*>(bytes->data() + off), size_t(len));
                               },
                               d_.config.max_ranges);
    }

    json hello = {{"proto", proto::kVersion}, {"texture", e->id}, {"version", tex->version()},
                  {"frames", tex->frame_count()}, {"vertices", tex->vertex_count()}, {"texture_fps", tex->fps()},
                  {"fps", tex->fps()}, {"seed", std::to_string(start.seed)}, {"start_index", start.index},
                  {"count", n}};
    add_encoding(hello, delta, *tex);
    send_frames(res, tex, start, n, dump(hello), acquire_stream_slot(), delta);
}

void HttpApi::texture_stream(const Request& req, Response& res) {
    auto e = texture(req.matches[1]);
    auto tex = e->texture;
    double fps = query_number_range(req, "fps", std::clamp<double>(tex->fps(), d_.config.min_fps, d_.config.max_fps),
                                    d_.config.min_fps, d_.config.max_fps);
    const uint64_t seed = seed_param(req);
    const bool delta = delta_param(req, *e);
    auto cursor = cursor_param(req, *tex);
    auto player = std::shared_ptr<Player>(make_player(tex, d_.morph_cache, cursor, seed).release());
    player->set_delta_frames(delta);
    const Cursor start = player->cursor();
    auto slot = acquire_stream_slot();

    json hello = {{"proto", proto::kVersion}, {"texture", e->id}, {"version", tex->version()},
                  {"frames", tex->frame_count()}, {"vertices", tex->vertex_count()}, {"texture_fps", tex->fps()},
                  {"fps", fps}, {"seed", std::to_string(start.seed)}, {"start_index", start.index}};
    add_encoding(hello, delta, *tex);
    res.set_header("X-Motex-Cursor", encode_cursor(start));   // the start; CURSOR messages follow
    res.set_header("X-Motex-Seed", std::to_string(start.seed));
    res.set_header("X-Motex-Start-Index", std::to_string(start.index));
    res.set_header("X-Motex-Version", tex->version());
    res.set_header("Cache-Control", "no-store");
    auto plan = std::make_shared<StreamPlan>();
    plan->next = [player]() -> const PlayedFrame& { return player->next(); };
    plan->cursor = [player] { return player->cursor(); };
    plan->stop_reason = [e]() -> const char* { return e->removed ? proto::kEndTextureRemoved : nullptr; };
    plan->hello_json = dump(hello);
    plan->fps = fps;
    plan->cursor_every = frames_per_second(fps);
    plan->delta = delta;
    res.set_chunked_content_provider(proto::kContentType, [this, plan, slot, player](size_t, httplib::DataSink& sink) {
        return run_logged(sink, *plan);
    });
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
    auto r = d_.library.reload();
    d_.log("library: reload: " + std::to_string(r.loaded) + " loaded, " + std::to_string(r.removed) + " removed, " +
           std::to_string(r.failed) + " failed");
    send_json(res, 200, dump({{"loaded", r.loaded}, {"unchanged", r.unchanged}, {"removed", r.removed},
                              {"failed", r.failed}, {"textures", d_.library.size()}}));
}

void HttpApi::get_job(const Request& req, Response& res) {
    std::string id = req.matches[1];
    check_id(id, "id");
    auto job = d_.jobs.get(id);
    if (!job) throw not_found("job", id);
    send_json(res, 200, dump(job->to_json()));
}

// ---- sessions -----------------------------------------------------------------------------

static json session_json(Session& s) {
    Cursor c;
    {
        std::lock_guard lock(s.mutex);
        c = s.player->cursor();
    }
    return {{"session", s.id}, {"texture", s.entry->id}, {"version", s.entry->texture->version()},
            {"seed", std::to_string(s.seed)}, {"index", c.index}, {"cursor", encode_cursor(c)},
            {"streaming", s.streaming.load()}};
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
    const bool delta = delta_param(req, *s->entry);
    auto slot = acquire_stream_slot();
    Cursor start, end;
    {
        SessionClaim claim(s);   // 409 while a live stream has it
        std::lock_guard lock(s->mutex);
        start = s->player->cursor();
        for (int64_t i = 0; i < n; ++i) s->player->next();
        end = s->player->cursor();
    }
    auto tex = s->entry->texture;
    json hello = {{"proto", proto::kVersion}, {"texture", s->entry->id}, {"version", tex->version()},
                  {"frames", tex->frame_count()}, {"vertices", tex->vertex_count()}, {"texture_fps", tex->fps()},
                  {"fps", tex->fps()}, {"seed", std::to_string(start.seed)}, {"start_index", start.index},
                  {"session", s->id}, {"count", n}};
    add_encoding(hello, delta, *tex);
    res.set_header("X-Motex-Seed", std::to_string(s->seed));
    send_frames(res, tex, start, n, dump(hello), std::move(slot), delta);
}

// A stream's body: errors after the headers went out can only be logged and end the response.
bool HttpApi::run_logged(httplib::DataSink& sink, const StreamPlan& plan) {
    try {
        return run_stream(sink, plan, d_.metrics, d_.shutdown);
    } catch (const std::exception& ex) {
        d_.log("stream error: " + std::string(ex.what()));
        return false;
    }
}

// A cached body: one write (server/response_cache.h) of the part asked for.
static bool write_cached(httplib::DataSink& sink, const CachedResponse& r, size_t offset, size_t length,
                         Metrics& metrics) {
    if (offset > r.body.size() || length > r.body.size() - offset) return false;
    if (!sink.write(reinterpret_cast<const char*>(r.body.data() + offset), length)) return false;
    metrics.bytes_sent += length;
    if (offset == 0 && length == r.body.size()) metrics.frames_sent += r.frames;
    thread_stream_bytes() += length;
    return true;
}

// N frames from `start` as one response with a Content-Length: a first, measuring pass (no frame
// copies) gives the exact body length and the final cursor for the headers; the body then goes to
// the socket as it is, with no chunk framing or per-chunk copies. A body requested before (same
// start cursor and HELLO) comes from the response cache instead.
void HttpApi::send_frames(Response& res, std::shared_ptr<const MotionTexture> tex, const Cursor& start, int64_t n,
                          std::string hello_json, std::shared_ptr<StreamSlot> slot, bool delta) {
    ResponseCache* cache = d_.responses && d_.responses->enabled() ? d_.responses : nullptr;
    std::string key;
    if (cache) {
        key = encode_cursor(start) + '\n' + hello_json;
        if (auto hit = cache->get(key)) {
            res.set_header("X-Motex-Cursor", hit->end_cursor);
            res.set_header("X-Motex-Next-Index", std::to_string(hit->next_index));
            res.set_header("X-Motex-Start-Index", std::to_string(start.index));
            res.set_header("X-Motex-Version", tex->version());
            set_ranged_body(res, hit->body.size(), proto::kContentType,
                            [this, hit, slot](uint64_t offset, uint64_t length, httplib::DataSink& sink) {
                                WriterGate::Hold writing(d_.writers);
                                return write_cached(sink, *hit, size_t(offset), size_t(length), d_.metrics);
                            },
                            d_.config.max_ranges);
            return;
        }
    }
    // Plays the frames from `start`: once to measure the body, then once per provider call
    // (httplib calls it once, or once per range of a Range request).
    auto new_plan = [this, tex, start, n, hello_json, delta] {
        auto player = std::shared_ptr<Player>(make_player(tex, d_.morph_cache, start, 0).release());
        player->set_delta_frames(delta);
        auto plan = std::make_shared<StreamPlan>();
        plan->next = [player]() -> const PlayedFrame& { return player->next(); };
        plan->cursor = [player] { return player->cursor(); };
        plan->hello_json = hello_json;
        plan->count = uint64_t(n);
        plan->cursor_every = frames_per_second(tex->fps());
        plan->delta = delta;
        return plan;
    };
    auto counter = new_plan();
    const uint64_t length = measure_stream(*counter);
    const Cursor end = counter->cursor();
    res.set_header("X-Motex-Cursor", encode_cursor(end));
    res.set_header("X-Motex-Next-Index", std::to_string(end.index));
    res.set_header("X-Motex-Start-Index", std::to_string(start.index));
    res.set_header("X-Motex-Version", tex->version());
    // Range requests never fill the cache (their body is not the whole one).
    const bool ranged = request_context().range.has_value();
    std::shared_ptr<void> capture = cache && !ranged ? cache->admit(key, length) : nullptr;
    if (!capture) {
        set_ranged_body(res, length, proto::kContentType,
                        [this, new_plan, slot, length](uint64_t offset, uint64_t part, httplib::DataSink& sink) {
                            WriterGate::Hold writing(d_.writers);   // waits its turn to write
                            auto plan = new_plan();
                            if (offset == 0 && part == length) return run_logged(sink, *plan);
                            return write_window(sink, offset, part,
                                                [&](httplib::DataSink& w) { return run_logged(w, *plan); });
                        },
                        d_.config.max_ranges);
        return;
    }
    // Second request for this body: keep a copy of what goes out for the next ones.
    auto entry = std::make_shared<CachedResponse>();
    entry->end_cursor = encode_cursor(end);
    entry->next_index = end.index;
    entry->frames = uint64_t(n);
    res.set_content_provider(length, proto::kContentType,
                             [this, new_plan, slot, cache, key, entry, length, capture](
                                 size_t offset, size_t part, httplib::DataSink& sink) {
                                 WriterGate::Hold writing(d_.writers);
                                 auto plan = new_plan();
                                 if (offset != 0 || part != length)   // a range: not the whole body
                                     return write_window(sink, offset, part,
                                                         [&](httplib::DataSink& w) { return run_logged(w, *plan); });
                                 entry->body.reserve(length);
                                 httplib::DataSink tee;
                                 tee.write = [&](const char* d, size_t l) {
                                     entry->body.insert(entry->body.end(), d, d + l);
                                     // Cached before the last bytes go out: a client that asks
                                     // again as soon as it has them must find the entry.
                                     if (entry->body.size() == length) cache->put(key, entry);
                                     return sink.write(d, l);
                                 };
                                 tee.is_writable = sink.is_writable;
                                 return run_logged(tee, *plan);
                             });
}

void HttpApi::session_stream(const Request& req, Response& res) {
    auto s = session(req.matches[1]);
    auto tex = s->entry->texture;
    double fps = query_number_range(req, "fps", std::clamp<double>(tex->fps(), d_.config.min_fps, d_.config.max_fps),
                                    d_.config.min_fps, d_.config.max_fps);
    const bool delta = delta_param(req, *s->entry);
    auto claim = std::make_shared<SessionClaim>(s);   // 409 if already streamed
    auto slot = acquire_stream_slot();
    Cursor start;
    {
        std::lock_guard lock(s->mutex);
        s->player->set_delta_frames(delta);
        start = s->player->cursor();
    }
    json hello = {{"proto", proto::kVersion}, {"texture", s->entry->id}, {"version", tex->version()},
                  {"frames", tex->frame_count()}, {"vertices", tex->vertex_count()}, {"texture_fps", tex->fps()},
                  {"fps", fps}, {"seed", std::to_string(s->seed)}, {"start_index", start.index}, {"session", s->id}};
    add_encoding(hello, delta, *tex);
    res.set_header("X-Motex-Cursor", encode_cursor(start));
    res.set_header("X-Motex-Seed", std::to_string(s->seed));
    res.set_header("X-Motex-Start-Index", std::to_string(start.index));
    res.set_header("X-Motex-Version", tex->version());
    res.set_header("Cache-Control", "no-store");
    auto plan = std::make_shared<StreamPlan>();
    Session* sp = s.get();
    plan->next = [sp]() -> const PlayedFrame& {
        // Only this stream calls next() while it holds the claim; the mutex orders it with
        // request_transition and state reads. The returned frame stays valid until our next call.
        std::lock_guard lock(sp->mutex);
        return sp->player->next();
    };
    plan->cursor = [sp] {
        std::lock_guard lock(sp->mutex);
        return sp->player->cursor();
    };
    auto entry = s->entry;
    plan->stop_reason = [sp, entry]() -> const char* {
        if (sp->closed) return proto::kEndSessionClosed;
        if (entry->removed) return proto::kEndTextureRemoved;
        return nullptr;
    };
    plan->hello_json = dump(hello);
    plan->fps = fps;
    plan->cursor_every = frames_per_second(fps);
    plan->delta = delta;
    res.set_chunked_content_provider(proto::kContentType, [this, plan, slot, claim, s](size_t, httplib::DataSink& sink) {
        return run_logged(sink, *plan);
    });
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
    {
        std::lock_guard lock(s->mutex);
        try {
            s->player->request_transition(uint32_t(to));
        } catch (const UsageError& e) {
            throw bad_parameter("to", e.what());
        }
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

void HttpApi::metrics(const Request&, Response& res) {
    MetricsSnapshot s;
    s.sessions = d_.sessions.size();
    s.textures = d_.library.size();
    s.morph_hits = d_.morph_cache->hits();
    s.morph_misses = d_.morph_cache->misses();
    s.morph_bytes = d_.morph_cache->bytes();
    s.morph_entries = d_.morph_cache->entries();
    if (d_.responses) {
        s.response_hits = d_.responses->hits();
        s.response_misses = d_.responses->misses();
        s.response_bytes = d_.responses->bytes();
    }
    s.jobs = d_.jobs.counts();
    res.set_content(render_prometheus(d_.metrics, s), "text/plain; version=0.0.4");
}

// ---- install --------------------------------------------------------------------------------

void HttpApi::install(httplib::Server& svr) {
    const Config& cfg = d_.config;
    svr.set_pre_routing_handler([](const Request&, Response& res) {
        auto& info = request_info();
        info.start = clock_type::now();
        info.id = new_request_id();
        thread_stream_bytes() = 0;
        res.set_header("X-Request-Id", info.id);
        return httplib::Server::HandlerResponse::Unhandled;
    });
    svr.set_logger([this](const Request& req, const Response& res) {
        auto& info = request_info();
        double ms = std::chrono::duration<double, std::milli>(clock_type::now() - info.start).count();
        uint64_t bytes = res.body.size() + thread_stream_bytes();
        d_.metrics.count_request(res.status);
        char line[96];
        std::snprintf(line, sizeof line, " %d %llub %.1fms", res.status, (unsigned long long)bytes, ms);
        d_.log("req=" + info.id + " " + req.method + " " + req.path + line);
    });
    svr.set_error_handler([](const Request&, Response& res) {
        if (request_context().body_over_limit) {   // a chunked body ran past its cap
            res.status = 413;
            res.set_header("Connection", "close");
            return send_error(res, 413, "too_large",
                              "the request body is over the limit of " +
                                  std::to_string(request_context().body_limit) + " bytes");
        }
        if (!res.body.empty()) return;
        std::string msg = res.status == 413 ? "the request body is over the upload limit"
                          : res.status == 404 ? "no such endpoint"
                                              : "request failed";
        send_error(res, res.status, default_code(res.status), msg);
    });
    svr.set_exception_handler([this](const Request&, Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
            if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
            what = e.what();
        } catch (...) {
        }
        d_.log("req=" + request_info().id + " internal error: " + what);
        send_error(res, 500, "internal", "internal error: " + what);
    });

    auto bind = [this](void (HttpApi::*fn)(const Request&, Response&)) {
        return wrap([this, fn](const Request& req, Response& res) { (this->*fn)(req, res); });
    };

    svr.Get("/healthz", wrap([](const Request&, Response& res) { send_json(res, 200, R"({"status":"ok"})"); }));
    svr.Get("/readyz", wrap([this](const Request&, Response& res) {
        if (d_.shutdown.stopping()) return send_error(res, 503, "unavailable", "motexd is shutting down");
        if (!ready_) return send_error(res, 503, "unavailable", "motexd is loading its library");
        send_json(res, 200, dump({{"status", "ready"}, {"textures", d_.library.size()}}));
    }));
    svr.Get("/metrics", bind(&HttpApi::metrics));

    const std::string id = "([^/]*)";
    svr.Get("/v1/textures", bind(&HttpApi::list_textures));
    svr.Get("/v1/textures/" + id + "/topology", bind(&HttpApi::get_topology));
    svr.Get("/v1/textures/" + id + "/heatmap\\.png", bind(&HttpApi::get_heatmap));
    svr.Get("/v1/textures/" + id + "/frames", bind(&HttpApi::texture_frames));
    svr.Get("/v1/textures/" + id + "/stream", bind(&HttpApi::texture_stream));
    svr.Get("/v1/textures/(.*)", bind(&HttpApi::get_texture));   // also catches ids with '/': 400
    svr.Delete("/v1/textures/(.*)", bind(&HttpApi::delete_texture));

    // Uploads: auth and size are checked before the body is read.
    const size_t max_upload = cfg.max_upload_bytes;
    svr.Put("/v1/textures/(.*)", [this, max_upload](const Request& req, Response& res,
                                                   const httplib::ContentReader& reader) {
        wrap([&](const Request& rq, Response& rs) {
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
            fs::path work = fs::temp_directory_path() / (upload_dir_prefix() + random_hex(8));
            fs::create_directories(work);
            fs::path input;
            try {
                if (glb) {
                    input = work / (tid + ".glb");
                    std::ofstream f(input, std::ios::binary);
                    f.write(reinterpret_cast<const char*>(body.data()), std::streamsize(body.size()));
                    if (!f) throw std::runtime_error("cannot write " + input.string());
                } else {
                    input = work / tid;
                    fs::create_directories(input);
                    try {
                        extract_obj_tar(body, input);
                    } catch (const TarError& ex) {
                        throw ApiError(400, "bad_archive", ex.what(), "body");
                    }
                }
            } catch (...) {
                std::error_code ec;
                fs::remove_all(work, ec);
                throw;
            }
            body.clear();
            body.shrink_to_fit();
            int build_threads = d_.config.build_threads;
            LoadLimits limits;   // what one upload may make the builder allocate (--max-upload-*)
            limits.max_frames = d_.config.max_upload_frames;
            limits.max_vertices = d_.config.max_upload_vertices;
            limits.max_seconds = d_.config.max_upload_seconds;
            limits.max_output_bytes = d_.config.max_upload_output_bytes;
            // The folder goes with the job function: after the build, or unrun when the queue drops it.
            struct Cleanup {
                fs::path p;
                ~Cleanup() {
                    std::error_code ec;
                    fs::remove_all(p, ec);
                }
            };
            auto cleanup = std::shared_ptr<Cleanup>(new Cleanup{work});   // no temporary: its destructor would remove it
            auto job = d_.jobs.submit(tid, [this, tid, work, input, fps, build_threads, limits, cleanup](Job& jb) {
                jb.set_stage("load", 0);
                LoadOptions opts;
                opts.fps = float(fps);
                opts.limits = limits;   // a .glb's external buffers: only files in `work`
                MeshSequence seq;
                try {
                    seq = load_animation(input.string(), opts);
                } catch (const InputError& e) {
                    // Name the file as uploaded (relative to the upload), not where it was unpacked.
                    throw InputError(fs::path(e.file()).lexically_relative(work).string(), e.location(), e.message());
                }
                if (seq.name.empty()) seq.name = tid;
                jb.set_stage("build", 0.05);
                BuildParams params;
                params.threads = build_threads;
                MtexContents contents = build_texture(seq, params, [this, &jb](std::string_view stage, double done, double total) {
                    double frac = total > 0 ? std::clamp(done / total, 0.0, 1.0) : 0.0;
                    jb.set_stage(stage, 0.05 + 0.85 * frac);
                    return !d_.shutdown.stopping();
                });
                jb.set_stage("write", 0.92);
                auto e = d_.library.put(tid, serialize_mtex(contents));
                d_.log("library: built " + tid + " version " + e->texture->version());
            });
            d_.log("job " + job->id() + ": building " + tid + " from " + (glb ? "glb" : "tar of obj"));
            res.set_header("Location", "/v1/jobs/" + job->id());
            send_json(rs, 202, dump(job->to_json()));
        })(req, res);
    });
    svr.Post("/v1/library/reload", bind(&HttpApi::reload));
    svr.Get("/v1/jobs/(.*)", bind(&HttpApi::get_job));

    svr.Post("/v1/sessions", bind(&HttpApi::create_session));
    svr.Get("/v1/sessions/" + id + "/frames", bind(&HttpApi::session_frames));
    svr.Get("/v1/sessions/" + id + "/stream", bind(&HttpApi::session_stream));
    svr.Post("/v1/sessions/" + id + "/transition", bind(&HttpApi::session_transition));
    svr.Get("/v1/sessions/(.*)", bind(&HttpApi::get_session));
    svr.Delete("/v1/sessions/(.*)", bind(&HttpApi::delete_session));

    if (!d_.web_root.empty()) {
        auto files = std::make_shared<StaticFiles>(d_.web_root);   // server/static_files.h
        svr.Get("/.*", wrap([files](const Request& req, Response& res) {
            if (!files->serve(req.path, res)) throw ApiError(404, "not_found", "no such file");
        }));
        d_.log("serving the viewer from " + d_.web_root.string());
    } else {
        svr.Get("/", [](const Request&, Response& res) { res.set_content(kNoViewerPage, "text/html; charset=utf-8"); });
    }
}

}  // namespace motex::server
