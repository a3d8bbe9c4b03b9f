// Installing the API on the server: routes, request ids, request logging, error mapping, auth,
// /healthz, /readyz, /metrics and the static viewer (server/http_api.h).
#include "server/http_api.h"

#include <chrono>
#include <cstdio>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/runtime/cursor.h"
#include "core/format/error.h"
#include "core/runtime/morph_cache.h"
#include "server/api_common.h"
#include "server/connection_context.h"
#include "server/params.h"
#include "server/request_head.h"
#include "server/request_id.h"
#include "server/static_files.h"
#include "server/token_compare.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using httplib::Request;
using httplib::Response;

namespace motex::server {

namespace {

using clock_type = std::chrono::steady_clock;

// The request being answered on this connection (server/connection_context.h).
struct RequestInfo {
    clock_type::time_point& start;
    std::string& id;
};
RequestInfo request_info() {
    ConnectionContext& c = ConnectionContext::current();
    return {c.request_start, c.request_id};
}

// Sessions' own errors as HTTP errors.
ApiError session_error(const SessionError& e) {
    switch (e.kind) {
        case SessionError::Kind::Busy: return ApiError(409, "conflict", e.what());
        case SessionError::Kind::Full: return unavailable(e.what(), e.retry_after);
        case SessionError::Kind::ClientLimit: {
            ApiError a(429, "too_many_sessions", e.what());
            a.retry_after = e.retry_after;
            return a;
        }
    }
    return ApiError(500, "internal", e.what());
}

const char* kNoViewerPage =
    "<!doctype html><html><head><meta charset=\"utf-8\"><title>motexd</title></head><body>"
    "<h1>motexd</h1><p>The web viewer is not built. Build <code>web/dist</code> (or pass "
    "<code>--web-root</code>) to get it here.</p><p>API: <a href=\"/v1/textures\">/v1/textures</a>, "
    "<a href=\"/metrics\">/metrics</a>, <a href=\"/healthz\">/healthz</a>.</p></body></html>\n";

}   // namespace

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

namespace {
LoadLimits upload_limits(const Config& c) {
    LoadLimits l;
    l.max_frames = c.max_upload_frames;
    l.max_vertices = c.max_upload_vertices;
    l.max_seconds = c.max_upload_seconds;
    l.max_output_bytes = c.max_upload_output_bytes;
    return l;
}
}   // namespace

HttpApi::HttpApi(Deps deps)
    : d_(std::move(deps)),
      cors_(CorsPolicy::parse(d_.config.cors_origins)),
      frames_({d_.metrics, d_.shutdown, d_.morph_cache, d_.writers, d_.responses, d_.config.max_ranges, d_.log,
               d_.config.recorded_bodies_bytes}),
      uploads_({d_.jobs, d_.library, d_.shutdown, d_.log, d_.config.build_threads, upload_limits(d_.config)}) {
    // Without pacers every stream holds a worker thread: keep threads for plain requests.
    size_t t = worker_threads(d_.config);
    size_t cap = t > 128 ? t - 64 : std::max<size_t>(1, t / 2);
    stream_limit_ = d_.config.pacers > 0 ? d_.config.max_streams : std::min(d_.config.max_streams, cap);
}

HttpApi::Handler HttpApi::wrap(Handler h) {
    return [this, h = std::move(h)](const Request& req, Response& res) {
        try {
            h(req, res);
        } catch (const ApiError& e) {
            send_error(res, e);
        } catch (const SessionError& e) {
            send_error(res, session_error(e));
        } catch (const CursorError& e) {
            send_error(res, 400, "bad_parameter", std::string("bad cursor: ") + e.what(), "cursor");
        } catch (const UsageError& e) {
            send_error(res, 400, "bad_request", e.what());
        } catch (const InputError& e) {
            send_error(res, 400, "bad_input", e.what());
        } catch (const MorphBusy& e) {
            // Every morph-computation slot stayed busy: transient, like a full stream table.
            send_error(res, unavailable(e.what(), d_.config.retry_after));
        } catch (const MorphTooLarge& e) {
            d_.log("req=" + request_info().id + " " + e.what() + " (raise --morph-cache-bytes)");
            send_error(res, 500, "morph_too_large", e.what());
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

std::shared_ptr<StreamSlot> HttpApi::acquire_stream_slot() {
    if (d_.shutdown.stopping()) throw unavailable("motexd is shutting down", d_.config.retry_after);
    auto slot = StreamSlot::try_acquire(d_.metrics, stream_limit_);
    if (!slot)
        throw unavailable("too many concurrent streams (" + std::to_string(stream_limit_) + ")", d_.config.retry_after);
    return slot;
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
    for (auto t :
         {ReloadTrigger::Start, ReloadTrigger::Signal, ReloadTrigger::Api, ReloadTrigger::Watch, ReloadTrigger::Poll})
        s.library_reloads[to_string(t)] = d_.library.reloads(t);
    res.set_content(render_prometheus(d_.metrics, s), "text/plain; version=0.0.4");
}

// Sets the CORS fields (server/cors.h) on a /v1 answer; answers a preflight itself: 204 for a
// listed origin, 403 with a JSON error (and no Allow-Origin, so the browser stops there) for
// another. A preflight never needs the token: the request it announces still does.
bool HttpApi::answer_cors(const Request& req, Response& res) const {
    const std::string origin = req.get_header_value("Origin");
    for (auto& [name, value] : cors_.headers_for(origin)) res.set_header(name, value);
    if (req.method != "OPTIONS") return false;
    if (cors_.allows(origin)) {
        res.status = 204;
    } else {
        send_error(res, 403, "origin_not_allowed",
                   origin.empty() ? std::string("a preflight needs an Origin field")
                                  : "origin " + origin + " is not in --cors-origins");
    }
    return true;
}

// ---- install --------------------------------------------------------------------------------

void HttpApi::install(httplib::Server& svr) {
    svr.set_pre_routing_handler([this](const Request& req, Response& res) {
        auto info = request_info();
        info.start = clock_type::now();
        info.id = new_request_id();
        thread_stream_bytes() = 0;
        ConnectionContext::current().route = kUnmatchedRoute;
        res.set_header("X-Request-Id", info.id);
        if (req.path.rfind("/v1/", 0) == 0 && cors_.enabled() && answer_cors(req, res))
            return httplib::Server::HandlerResponse::Handled;
        return httplib::Server::HandlerResponse::Unhandled;
    });
    // One request's log line and duration metric, from its connection's context.
    auto log_request = [this](ConnectionContext& c, const std::string& method, const std::string& path, int status,
                              uint64_t body_bytes) {
        const auto now = clock_type::now();
        // A request httplib refused before routing (a bad request line) never set a start.
        const bool timed = c.request_start != clock_type::time_point{};
        double ms = timed ? std::chrono::duration<double, std::milli>(now - c.request_start).count() : 0;
        uint64_t bytes = body_bytes + c.stream_bytes;
        d_.metrics.observe_request(c.route, status, ms / 1000);
        c.route = kUnmatchedRoute;   // the next request on this connection starts unmatched
        c.request_start = {};
        char line[96];
        std::snprintf(line, sizeof line, " %d %llub %.1fms", status, (unsigned long long)bytes, ms);
        d_.log("req=" + (c.request_id.empty() ? new_request_id() : c.request_id) + " " + method + " " + path + line);
        c.request_id.clear();   // never the id of a later request the pre-routing handler does not see
    };
    svr.set_logger([log_request](const Request& req, const Response& res) {
        ConnectionContext& c = ConnectionContext::current();
        if (c.detached || c.detached_body) {   // a pacer goes on writing the body: logged when it ends
            c.log_end = [log_request, method = req.method, path = req.path, status = res.status](ConnectionContext& e) {
                log_request(e, method, path, status, 0);
            };
            return;
        }
        log_request(c, req.method, req.path, res.status, res.body.size());
    });
    // httplib runs this just before it writes the response head (after ranges and its own
    // headers). A head sent alone is a segment, and a wake-up of the reader, of its own.
    // content_length_ / is_chunked_content_provider_ are httplib's (public) provider fields.
    svr.set_post_routing_handler([](const Request& req, Response& res) {
        request_context().body_follows =
            req.method != "HEAD" && (!res.body.empty() || res.content_length_ > 0 || res.is_chunked_content_provider_);
    });
    svr.set_error_handler([](const Request&, Response& res) {
        // httplib refused the request before routing (a bad request line, a URI too long): it
        // still gets its own id, in its answer and in the log line.
        if (auto info = request_info(); info.start == clock_type::time_point{} && info.id.empty()) {
            info.id = new_request_id();
            res.set_header("X-Request-Id", info.id);
        }
        if (request_context().body_over_limit) {   // a chunked body ran past its cap
            res.status = 413;
            res.set_header("Connection", "close");
            return send_error(
                res, 413, "too_large",
                "the request body is over the limit of " + std::to_string(request_context().body_limit) + " bytes");
        }
        if (!res.body.empty()) return;
        std::string msg = res.status == 413 ? "the request body is over the upload limit"
            : res.status == 404             ? "no such endpoint"
                                            : "request failed";
        send_error(res, res.status, default_code(res.status), msg);
    });
    svr.set_exception_handler([this](const Request&, Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
            if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
            what = e.what();
        } catch (...) {}
        d_.log("req=" + request_info().id + " internal error: " + what);
        send_error(res, 500, "internal", "internal error: " + what);
    });

    auto bind = [this](void (HttpApi::*fn)(const Request&, Response&)) {
        return wrap([this, fn](const Request& req, Response& res) { (this->*fn)(req, res); });
    };
    // Every route is registered with its pattern as its metrics label (never the raw path, so the
    // label set stays bounded); the handler marks the connection with it for the logger.
    auto tagged = [this](const char* method, const char* pattern, Handler h) {
        const RouteId route = d_.metrics.add_route(method, pattern);
        return [route, h = std::move(h)](const Request& req, Response& res) {
            ConnectionContext::current().route = route;
            h(req, res);
        };
    };
    auto get = [&](const char* pattern, const std::string& regex, Handler h) {
        svr.Get(regex, tagged("GET", pattern, std::move(h)));
    };
    auto post = [&](const char* pattern, const std::string& regex, Handler h) {
        svr.Post(regex, tagged("POST", pattern, std::move(h)));
    };
    auto del = [&](const char* pattern, const std::string& regex, Handler h) {
        svr.Delete(regex, tagged("DELETE", pattern, std::move(h)));
    };

    get("/healthz", "/healthz", wrap([](const Request&, Response& res) { send_json(res, 200, R"({"status":"ok"})"); }));
    get("/readyz", "/readyz", wrap([this](const Request&, Response& res) {
            if (d_.shutdown.stopping()) return send_error(res, 503, "unavailable", "motexd is shutting down");
            if (!ready_) return send_error(res, 503, "unavailable", "motexd is loading its library");
            send_json(res, 200, dump({{"status", "ready"}, {"textures", d_.library.size()}}));
        }));
    get("/metrics", "/metrics", bind(&HttpApi::metrics));

    const std::string id = "([^/]*)";
    get("/v1/textures", "/v1/textures", bind(&HttpApi::list_textures));
    get("/v1/textures/{id}/topology", "/v1/textures/" + id + "/topology", bind(&HttpApi::get_topology));
    get("/v1/textures/{id}/heatmap.png", "/v1/textures/" + id + "/heatmap\\.png", bind(&HttpApi::get_heatmap));
    get("/v1/textures/{id}/basis", "/v1/textures/" + id + "/basis", bind(&HttpApi::get_basis));
    get("/v1/textures/{id}/frames", "/v1/textures/" + id + "/frames", bind(&HttpApi::texture_frames));
    get("/v1/textures/{id}/stream", "/v1/textures/" + id + "/stream", bind(&HttpApi::texture_stream));
    get("/v1/textures/{id}/streams", "/v1/textures/" + id + "/streams", bind(&HttpApi::texture_mux));
    post("/v1/textures/{id}/streams", "/v1/textures/" + id + "/streams", bind(&HttpApi::texture_mux));
    get("/v1/textures/{id}", "/v1/textures/(.*)", bind(&HttpApi::get_texture));   // also catches ids with '/': 400
    del("/v1/textures/{id}", "/v1/textures/(.*)", bind(&HttpApi::delete_texture));

    // Uploads: auth and size are checked before the body is read (server/uploads.cpp).
    const RouteId put_route = d_.metrics.add_route("PUT", "/v1/textures/{id}");
    svr.Put("/v1/textures/(.*)",
            [this, put_route](const Request& req, Response& res, const httplib::ContentReader& reader) {
                ConnectionContext::current().route = put_route;
                wrap([&](const Request& rq, Response& rs) { put_texture(rq, rs, reader); })(req, res);
            });
    post("/v1/library/reload", "/v1/library/reload", bind(&HttpApi::reload));
    get("/v1/jobs/{id}", "/v1/jobs/(.*)", bind(&HttpApi::get_job));

    post("/v1/sessions", "/v1/sessions", bind(&HttpApi::create_session));
    get("/v1/sessions/{id}/frames", "/v1/sessions/" + id + "/frames", bind(&HttpApi::session_frames));
    get("/v1/sessions/{id}/stream", "/v1/sessions/" + id + "/stream", bind(&HttpApi::session_stream));
    post("/v1/sessions/{id}/transition", "/v1/sessions/" + id + "/transition", bind(&HttpApi::session_transition));
    get("/v1/sessions/{id}", "/v1/sessions/(.*)", bind(&HttpApi::get_session));
    del("/v1/sessions/{id}", "/v1/sessions/(.*)", bind(&HttpApi::delete_session));

    if (!d_.web_root.empty()) {
        auto files = std::make_shared<StaticFiles>(d_.web_root);   // server/static_files.h
        get("/{file}", "/.*", wrap([files](const Request& req, Response& res) {
                if (!files->serve(req.path, res)) throw ApiError(404, "not_found", "no such file");
            }));
        d_.log("serving the viewer from " + d_.web_root.string());
    } else {
        get("/", "/",
            [](const Request&, Response& res) { res.set_content(kNoViewerPage, "text/html; charset=utf-8"); });
    }
}

}   // namespace motex::server
