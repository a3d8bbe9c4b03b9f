#include "cli/stream_client.h"

#include <algorithm>
#include <cctype>
#include <exception>
#include <httplib.h>
#include <thread>

#include "core/draco_codec.h"

namespace motex::client {

namespace {

std::string percent_decode(std::string_view s) {
    std::string out;
    out.reserve(s.size());
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(uint8_t(s[i + 1])) && std::isxdigit(uint8_t(s[i + 2]))) {
            out += char(std::stoi(std::string(s.substr(i + 1, 2)), nullptr, 16));
            i += 2;
        } else if (s[i] == '+') {
            out += ' ';
        } else {
            out += s[i];
        }
    }
    return out;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
    std::vector<std::string_view> out;
    size_t start = 0;
    for (;;) {
        size_t p = s.find(sep, start);
        out.push_back(s.substr(start, p == std::string_view::npos ? std::string_view::npos : p - start));
        if (p == std::string_view::npos) break;
        start = p + 1;
    }
    return out;
}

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

}  // namespace

// ---- URLs ---------------------------------------------------------------------------------

std::string percent_encode(std::string_view s) {
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (char ch : s) {
        uint8_t c = uint8_t(ch);
        if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
            out += char(c);
        } else {
            out += '%';
            out += hex[c >> 4];
            out += hex[c & 15];
        }
    }
    return out;
}

std::optional<std::string> Url::get(std::string_view key) const {
    for (auto& [k, v] : query)
        if (k == key) return v;
    return std::nullopt;
}

void Url::set(const std::string& key, const std::string& value) {
    for (auto& [k, v] : query)
        if (k == key) {
            v = value;
            return;
        }
    query.emplace_back(key, value);
}

void Url::erase(std::string_view key) {
    query.erase(std::remove_if(query.begin(), query.end(), [&](auto& kv) { return kv.first == key; }), query.end());
}

std::string Url::target() const {
    std::string t = path.empty() ? "/" : path;
    char sep = '?';
    for (auto& [k, v] : query) {
        t += sep;
        t += percent_encode(k);
        t += '=';
        t += percent_encode(v);
        sep = '&';
    }
    return t;
}

std::string Url::origin() const {
    bool v6 = host.find(':') != std::string::npos;
    return "http://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

Url parse_url(const std::string& text) {
    auto bad = [&](const std::string& why) { return UrlError("bad URL '" + text + "': " + why); };
    std::string_view s = text;
    auto scheme_end = s.find("://");
    if (scheme_end == std::string_view::npos)
        throw bad("expected http://HOST[:PORT]/PATH (e.g. http://127.0.0.1:8080/v1/textures/flag)");
    std::string scheme(s.substr(0, scheme_end));
    std::transform(scheme.begin(), scheme.end(), scheme.begin(), [](unsigned char c) { return std::tolower(c); });
    if (scheme == "https") throw bad("https is not supported (motexd speaks plain HTTP; terminate TLS in a proxy)");
    if (scheme != "http") throw bad("unsupported scheme '" + scheme + "' (only http)");
    s.remove_prefix(scheme_end + 3);
    if (auto frag = s.find('#'); frag != std::string_view::npos) s = s.substr(0, frag);
    size_t path_start = s.find_first_of("/?");
    std::string_view authority = s.substr(0, path_start);
    std::string_view rest = path_start == std::string_view::npos ? std::string_view{} : s.substr(path_start);
    if (authority.find('@') != std::string_view::npos) throw bad("user info (user@host) is not supported");
    Url u;
    std::string_view host = authority, port;
    if (!authority.empty() && authority[0] == '[') {
        auto close = authority.find(']');
        if (close == std::string_view::npos) throw bad("unclosed '[' in the host");
        host = authority.substr(1, close - 1);
        std::string_view after = authority.substr(close + 1);
        if (!after.empty()) {
            if (after[0] != ':') throw bad("junk after the IPv6 address");
            port = after.substr(1);
        }
    } else if (auto colon = authority.rfind(':'); colon != std::string_view::npos) {
        host = authority.substr(0, colon);
        port = authority.substr(colon + 1);
    }
    if (host.empty()) throw bad("no host");
    u.host = std::string(host);
    if (!port.empty()) {
        if (port.size() > 5 || !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }))
            throw bad("port '" + std::string(port) + "' is not a number");
        int p = std::stoi(std::string(port));
        if (p < 1 || p > 65535) throw bad("port " + std::string(port) + " is out of range");
        u.port = p;
    }
    auto q = rest.find('?');
    u.path = std::string(rest.substr(0, q));
    if (u.path.empty()) u.path = "/";
    if (q != std::string_view::npos) {
        for (auto part : split(rest.substr(q + 1), '&')) {
            if (part.empty()) continue;
            auto eq = part.find('=');
            std::string k = percent_decode(part.substr(0, eq));
            std::string v = eq == std::string_view::npos ? "" : percent_decode(part.substr(eq + 1));
            u.query.emplace_back(std::move(k), std::move(v));
        }
    }
    return u;
}

std::string with_endpoint(std::string path, std::string_view endpoint) {
    while (path.size() > 1 && path.back() == '/') path.pop_back();
    for (std::string_view last : {"/frames", "/stream"})
        if (path.size() >= last.size() && path.compare(path.size() - last.size(), last.size(), last) == 0) {
            path.resize(path.size() - last.size());
            break;
        }
    return path + "/" + std::string(endpoint);
}

Target classify(const Url& url) {
    Target t;
    std::string p = url.path;
    while (p.size() > 1 && p.back() == '/') p.pop_back();
    auto parts = split(p, '/');   // "", "v1", "textures", id, ...
    if (parts.size() >= 4 && parts[0].empty() && parts[1] == "v1") {
        std::string id = percent_decode(parts[3]);
        if (parts[2] == "textures") {
            t.texture = id;
            if (parts.size() == 4) t.kind = Endpoint::Texture;
            else if (parts.size() == 5 && parts[4] == "frames") t.kind = Endpoint::TextureFrames;
            else if (parts.size() == 5 && parts[4] == "stream") t.kind = Endpoint::TextureStream;
        } else if (parts[2] == "sessions") {
            t.session = id;
            if (parts.size() == 5 && parts[4] == "stream") t.kind = Endpoint::SessionStream;
            else if (parts.size() == 5 && parts[4] == "frames") t.kind = Endpoint::SessionFrames;
        }
    }
    return t;
}

// ---- errors -------------------------------------------------------------------------------

HttpError::HttpError(int status, std::string code, std::string message, std::string url)
    : std::runtime_error("HTTP " + std::to_string(status) + (code.empty() ? "" : " " + code) + " from " + url + ": " +
                         message),
      status_(status), code_(std::move(code)), message_(std::move(message)) {}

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
    } catch (const std::exception&) {
    }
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
                            if (cb.on_frame) cb.on_frame(m->frame_header(), m->draco(), proto::kHeaderSize + m->payload.size());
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
                        default:
                            break;   // decoder skips unknown types already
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
    if (!res) out.detail = "connection lost (" + httplib::to_string(res.error()) + ")";
    else if (!dec.preamble_seen()) out.detail = "empty response body";
    else out.detail = "the stream ended without END" + std::string(dec.buffered() ? " (inside a message)" : "");
    return out;
}

// ---- resuming reader ----------------------------------------------------------------------

bool interruptible_sleep(double seconds, const std::function<bool()>& keep_going) {
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
        if (keep_going && !keep_going()) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return !keep_going || keep_going();
}

ResumingStream::ResumingStream(Url first, ResumeUrlFn resume, ResumeOptions options)
    : first_(std::move(first)), resume_(std::move(resume)), opt_(std::move(options)) {}

StreamOutcome ResumingStream::run(const StreamCallbacks& user) {
    StreamCallbacks cb = user;
    bool progressed = false;
    cb.on_hello = [&](const proto::Hello& h) {
        if (hello_ && h.version != hello_->version)
            throw proto::StreamError("motex stream: the texture version changed on reconnect (" + hello_->version +
                                     " -> " + h.version + "); frames cannot be continued");
        hello_ = h;
        if (user.on_hello) user.on_hello(h);
    };
    cb.on_frame = [&](const proto::FrameHeader& h, std::span<const uint8_t> d, size_t bytes) {
        if (last_index_ && h.index <= *last_index_) {
            ++duplicates_;
            return;
        }
        if (last_index_ && h.index > *last_index_ + 1) missing_ += h.index - *last_index_ - 1;
        last_index_ = h.index;
        progressed = true;
        if (user.on_frame) user.on_frame(h, d, bytes);
    };
    cb.on_cursor = [&](uint64_t next, std::string_view c) {
        cursor_.assign(c);
        cursor_next_ = next;
        if (user.on_cursor) user.on_cursor(next, c);
    };
    cb.keep_going = [&] {
        if (opt_.keep_going && !opt_.keep_going()) return false;
        return !user.keep_going || user.keep_going();
    };

    int attempt = 0;
    double backoff = opt_.first_backoff;
    std::string why;
    for (;;) {
        Url url = (attempt == 0 && reconnects_ == 0) ? first_ : resume_(cursor_, cursor_next_);
        progressed = false;
        StreamOutcome o;
        try {
            o = read_stream(url, cb, opt_.read_timeout);
        } catch (const HttpError& e) {
            if (reconnects_ == 0 && attempt == 0) throw;   // the first request: report it as is
            if (!e.retryable()) throw;
            o.how = StreamEnd::Dropped;
            o.detail = e.what();
        } catch (const ConnectError& e) {
            if (reconnects_ == 0 && attempt == 0) throw;
            o.how = StreamEnd::Dropped;
            o.detail = e.what();
        }
        if (o.how == StreamEnd::Stopped || o.how == StreamEnd::Error) return o;
        if (o.how == StreamEnd::End && o.end_reason != proto::kEndShutdown && o.end_reason != proto::kEndLimit) return o;
        // Dropped, or the server asked us to go elsewhere: reconnect with the cursor.
        why = o.how == StreamEnd::End ? "END " + o.end_reason : o.detail;
        if (o.how == StreamEnd::End && o.end.contains("cursor") && o.end["cursor"].is_string()) {
            cursor_ = o.end["cursor"].get<std::string>();
            cursor_next_ = o.end.value("next_index", cursor_next_);
        }
        if (progressed) {
            attempt = 0;
            backoff = opt_.first_backoff;
        }
        ++attempt;
        if (attempt > opt_.max_attempts)
            throw ConnectError("giving up after " + std::to_string(opt_.max_attempts) + " reconnect attempts: " + why);
        ++reconnects_;
        if (opt_.on_reconnect) opt_.on_reconnect(attempt, why);
        if (attempt > 1) {
            if (!interruptible_sleep(backoff, cb.keep_going)) {
                o.how = StreamEnd::Stopped;
                return o;
            }
            backoff = std::min(opt_.max_backoff, backoff * 2);
        }
        if (!cb.keep_going()) {
            o.how = StreamEnd::Stopped;
            return o;
        }
    }
}

}  // namespace motex::client
