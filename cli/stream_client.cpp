#include "cli/stream_client.h"

#include <algorithm>
#include <cctype>
#include <exception>
#include <httplib.h>

#include "core/format/draco_codec.h"

namespace motex::client {

namespace {

std::string trim(std::string s) {
    const char* ws = " \t\r\n";
    s.erase(0, s.find_first_not_of(ws));
    s.erase(s.find_last_not_of(ws) + 1);
    return s;
}

std::unique_ptr<httplib::Client> make_client(const Url& url, double read_timeout) {
    auto c = std::make_unique<httplib::Client>(url.host, url.port);
    c->set_url_encode(false);   // Url::target() is already encoded
    c->set_connection_timeout(5, 0);
    auto sec = time_t(read_timeout);
    c->set_read_timeout(sec, time_t((read_timeout - double(sec)) * 1e6));
    c->set_write_timeout(10, 0);
    c->set_keep_alive(false);
    return c;
}

[[noreturn]] void throw_http(int status, const std::string& body, const Url& url) {
    auto [code, msg] = parse_error_body(body);
    if (msg.empty()) msg = "HTTP error " + std::to_string(status);
    throw HttpError(status, code, msg, url.str());
}

[[noreturn]] void throw_connect(const httplib::Error err, const Url& url) {
    std::string what = httplib::to_string(err);
    if (err == httplib::Error::Connection || err == httplib::Error::ConnectionTimeout)
        throw ConnectError("cannot connect to " + url.host + ":" + std::to_string(url.port) + " (" + what + ")");
    throw ConnectError("request to " + url.str() + " failed: " + what);
}

}   // namespace

// ---- errors -------------------------------------------------------------------------------

HttpError::HttpError(int status, std::string code, std::string message, std::string url)
    : std::runtime_error("HTTP " + std::to_string(status) + (code.empty() ? "" : " " + code) + " from " + url + ": " +
                         message),
      status_(status),
      code_(std::move(code)),
      message_(std::move(message)) {}

std::pair<std::string, std::string> parse_error_body(std::string_view body) {
    try {
        auto j = nlohmann::json::parse(body);
        if (j.is_object() && j.contains("error")) {
            const auto& e = j["error"];
            if (e.is_object()) {
                std::string code = e.value("code", std::string{});
                std::string msg = e.value("message", std::string{});
                return {code, msg};
            }
            if (e.is_string()) return {"", e.get<std::string>()};
        }
    } catch (const std::exception&) {}
    std::string text = trim(std::string(body.substr(0, 300)));
    // A proxy's HTML error page: keep its <title>, not the markup.
    if (auto a = text.find("<title>"); a != std::string::npos) {
        auto b = text.find("</title>", a);
        if (b != std::string::npos) text = text.substr(a + 7, b - a - 7);
    }
    return {"", text};
}

// ---- plain requests -----------------------------------------------------------------------

std::string get_body(const Url& url, double timeout_seconds) {
    auto c = make_client(url, timeout_seconds);
    auto res = c->Get(url.target());
    if (!res) throw_connect(res.error(), url);
    if (res->status != 200) throw_http(res->status, res->body, url);
    return res->body;
}

Topology fetch_topology(const Url& any, const std::string& texture_id) {
    Url u = any;
    u.path = "/v1/textures/" + percent_encode(texture_id) + "/topology";
    u.query.clear();
    auto c = make_client(u, 30);
    auto res = c->Get(u.target());
    if (!res) throw_connect(res.error(), u);
    if (res->status != 200) throw_http(res->status, res->body, u);
    const auto* p = reinterpret_cast<const uint8_t*>(res->body.data());
    DecodedMesh m;
    try {
        m = decode_mesh({p, res->body.size()});
    } catch (const std::exception& e) {
        throw proto::StreamError("the topology from " + u.str() + " is not a Draco mesh: " + e.what());
    }
    Topology t;
    t.vertex_count = uint32_t(m.positions.size() / 3);
    t.triangles = std::move(m.triangles);
    t.version = res->get_header_value("X-Motex-Version");
    return t;
}

// ---- one streamed GET ---------------------------------------------------------------------

StreamOutcome read_stream(const Url& url, const StreamCallbacks& cb, double read_timeout) {
    auto c = make_client(url, read_timeout);
    StreamOutcome out;
    int status = 0;
    std::string content_type, error_body;
    proto::StreamDecoder dec;
    bool finished = false, stopped = false;
    std::exception_ptr failure;

    httplib::Headers headers = {{"Accept", proto::kContentType}};
    auto res = c->Get(
        url.target(), headers,
        [&](const httplib::Response& r) {
            status = r.status;
            content_type = r.get_header_value("Content-Type");
            return true;
        },
        [&](const char* data, size_t n) {
            if (status != 200) {
                error_body.append(data, std::min<size_t>(n, 65536 - std::min<size_t>(65536, error_body.size())));
                return true;
            }
            try {
                out.bytes += n;
                if (cb.on_bytes) cb.on_bytes(n);
                dec.feed(data, n);
                while (auto m = dec.next()) {
                    switch (m->msg_type()) {
                        case proto::MsgType::Hello: {
                            nlohmann::json j;
                            try {
                                j = nlohmann::json::parse(m->text());
                            } catch (const std::exception& e) {
                                throw proto::StreamError(std::string("motex stream: HELLO is not JSON: ") + e.what());
                            }
                            if (cb.on_hello) cb.on_hello(proto::Hello::from_json(j));
                            break;
                        }
                        case proto::MsgType::Frame:
                            if (cb.on_frame)
                                cb.on_frame(m->frame_header(), m->draco(), proto::kHeaderSize + m->payload.size());
                            break;
                        case proto::MsgType::Cursor:
                            if (cb.on_cursor) cb.on_cursor(m->cursor_next_index(), m->cursor_text());
                            break;
                        case proto::MsgType::End:
                            out.how = StreamEnd::End;
                            try {
                                out.end = nlohmann::json::parse(m->text());
                                out.end_reason = out.end.value("reason", std::string{});
                            } catch (const std::exception&) {
                                out.end_reason = "";
                            }
                            finished = true;
                            return false;
                        case proto::MsgType::Error: {
                            out.how = StreamEnd::Error;
                            auto [code, msg] = parse_error_body(m->text());
                            out.error_code = code;
                            out.error_message = msg;
                            finished = true;
                            return false;
                        }
                        default: break;   // decoder skips unknown types already
                    }
                }
                if (cb.keep_going && !cb.keep_going()) {
                    stopped = true;
                    return false;
                }
                return true;
            } catch (...) {
                failure = std::current_exception();
                return false;
            }
        });
    if (failure) {
        try {
            std::rethrow_exception(failure);
        } catch (const proto::StreamError& e) {
            std::string hint;
            if (content_type.rfind(proto::kContentType, 0) != 0)
                hint = " (Content-Type is '" + content_type + "', not " + proto::kContentType + ")";
            throw proto::StreamError(std::string(e.what()) + hint + " from " + url.str());
        }
    }
    if (status == 0) {
        if (stopped) {
            out.how = StreamEnd::Stopped;
            return out;
        }
        throw_connect(res ? httplib::Error::Unknown : res.error(), url);
    }
    if (status != 200) throw_http(status, error_body, url);
    if (finished) return out;
    if (stopped) {
        out.how = StreamEnd::Stopped;
        return out;
    }
    out.how = StreamEnd::Dropped;
    if (!res)
        out.detail = "connection lost (" + httplib::to_string(res.error()) + ")";
    else if (!dec.preamble_seen())
        out.detail = "empty response body";
    else
        out.detail = "the stream ended without END" + std::string(dec.buffered() ? " (inside a message)" : "");
    return out;
}

}   // namespace motex::client
