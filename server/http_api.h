// The HTTP API of motexd (proto/openapi.yaml). One class, its handlers split by resource:
//   routes.cpp           install (routes, request ids, logging, error mapping), auth, /metrics
//   textures_api.cpp     /v1/textures/*, /v1/library/reload, /v1/jobs/*
//   basis_api.cpp        /v1/textures/{id}/basis (the source frames weights streams weigh)
//   sessions_api.cpp     /v1/sessions/*
//   uploads.cpp          PUT /v1/textures/{id} (the build job itself: server/upload_build.h)
//   frames_response.cpp  stream bodies and their X-Motex-* headers
// Below the router (library, sessions, jobs, streaming) nothing knows HTTP.
#pragma once
#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/runtime/morph_cache.h"
#include "server/config.h"
#include "server/cors.h"
#include "server/frames_response.h"
#include "server/httplib_fwd.h"
#include "server/jobs.h"
#include "server/library.h"
#include "server/response_cache.h"
#include "server/metrics.h"
#include "server/sessions.h"
#include "server/streaming.h"
#include "server/upload_build.h"
#include "server/writer_gate.h"

namespace motex::server {

class HttpApi {
public:
    struct Deps {
        const Config& config;
        Library& library;
        Sessions& sessions;
        JobQueue& jobs;
        Metrics& metrics;
        std::shared_ptr<MorphCache> morph_cache;
        Shutdown& shutdown;
        std::optional<std::string> token;   // nullopt: writes disabled (403)
        std::filesystem::path web_root;     // empty or missing index.html: placeholder page
        std::function<void(const std::string&)> log;
        WriterGate* writers = nullptr;        // bounds concurrent frames bodies; null: no bound
        ResponseCache* responses = nullptr;   // repeated frames responses; null: none
    };
    explicit HttpApi(Deps deps);

    // Routes, pre-routing (request id), logger, error and exception handlers, static files.
    void install(httplib::Server& server);

    void set_ready(bool r) { ready_ = r; }
    size_t stream_limit() const { return stream_limit_; }

private:
    using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;
    Handler wrap(Handler h);
    void require_auth(const httplib::Request& req) const;
    // CORS fields on a /v1 answer; true when it answered the request (a preflight) itself.
    bool answer_cors(const httplib::Request& req, httplib::Response& res) const;
    std::shared_ptr<Entry> texture(const std::string& id) const;
    std::shared_ptr<Session> session(const std::string& id) const;
    std::shared_ptr<StreamSlot> acquire_stream_slot();   // 503 when shutting down or over the limit

    // textures_api.cpp
    void list_textures(const httplib::Request&, httplib::Response&);
    void get_texture(const httplib::Request&, httplib::Response&);
    void get_topology(const httplib::Request&, httplib::Response&);
    void get_heatmap(const httplib::Request&, httplib::Response&);
    // basis_api.cpp
    void get_basis(const httplib::Request&, httplib::Response&);
    void texture_frames(const httplib::Request&, httplib::Response&);
    void texture_export(const httplib::Request&, httplib::Response&, const std::string& format,
                        std::shared_ptr<Entry> e, std::shared_ptr<Player> player, int64_t n);
    void texture_stream(const httplib::Request&, httplib::Response&);
    // mux_api.cpp: GET|POST /v1/textures/{id}/streams
    void texture_mux(const httplib::Request&, httplib::Response&);
    void delete_texture(const httplib::Request&, httplib::Response&);
    void reload(const httplib::Request&, httplib::Response&);
    void get_job(const httplib::Request&, httplib::Response&);
    // uploads.cpp
    void put_texture(const httplib::Request&, httplib::Response&, const httplib::ContentReader& reader);
    // sessions_api.cpp
    void create_session(const httplib::Request&, httplib::Response&);
    void get_session(const httplib::Request&, httplib::Response&);
    void session_frames(const httplib::Request&, httplib::Response&);
    void session_stream(const httplib::Request&, httplib::Response&);
    void session_transition(const httplib::Request&, httplib::Response&);
    void delete_session(const httplib::Request&, httplib::Response&);
    // routes.cpp
    void metrics(const httplib::Request&, httplib::Response&);

    Deps d_;
    CorsPolicy cors_;   // --cors-origins, applied before routing
    FramesResponder frames_;
    UploadBuilder uploads_;
    std::atomic<bool> ready_{false};
    size_t stream_limit_;
};

// The static viewer directory: `flag` if given, else MOTEX_WEB_ROOT (compile time), else
// <exe dir>/../web/dist, else the source tree's web/dist. Empty if none has index.html.
std::filesystem::path find_web_root(const std::string& flag);

}   // namespace motex::server
