// HTTP client for motexd streams (proto/STREAM.md), shared by `motex fetch` and `motex play`
// (bench_load has its own epoll client, bench/load/epoll_client.h): URL parsing, one streamed
// GET decoded message by message, and a resuming reader that reconnects with the last CURSOR
// and drops frames it already has, so that a cut connection loses no frame and repeats none.
//
// Over HTTP the body arrives in pieces of at most 4 KiB (cpp-httplib's content receiver);
// the bytes go through proto::StreamDecoder, which buffers until a whole message is present.
#pragma once
#include <chrono>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "proto/frame_decoder.h"
#include "proto/hello.h"
#include "proto/stream.h"

namespace motex::client {

// ---- URLs ---------------------------------------------------------------------------------

class UrlError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct Url {
    std::string host;
    int port = 80;
    std::string path = "/";                                   // percent-encoded as given
    std::vector<std::pair<std::string, std::string>> query;   // decoded names and values

    std::optional<std::string> get(std::string_view key) const;
    void set(const std::string& key, const std::string& value);   // replaces or appends
    void erase(std::string_view key);
    std::string target() const;   // path?query, encoded
    std::string origin() const;   // http://host:port
    std::string str() const { return origin() + target(); }
};

// http://HOST[:PORT]/PATH[?QUERY]. Throws UrlError naming what is wrong (https is refused:
// motexd speaks plain HTTP; put TLS in the proxy in front).
Url parse_url(const std::string& text);

// What a motexd URL points at.
enum class Endpoint { Texture, TextureFrames, TextureStream, SessionStream, SessionFrames, Other };
struct Target {
    Endpoint kind = Endpoint::Other;
    std::string texture;   // Texture*, from the path
    std::string session;   // Session*, from the path
};
Target classify(const Url& url);
// `path` with its trailing slashes removed and its endpoint set to `endpoint` ("frames" or
// "stream"): a texture or session path gets it appended, a .../frames or .../stream path replaced.
std::string with_endpoint(std::string path, std::string_view endpoint);

std::string percent_encode(std::string_view s);

// ---- errors -------------------------------------------------------------------------------

// A non-200 answer. message() is the server's JSON error message when there is one.
class HttpError : public std::runtime_error {
public:
    HttpError(int status, std::string code, std::string message, std::string url);
    int status() const { return status_; }
    const std::string& code() const { return code_; }
    const std::string& message() const { return message_; }
    // 502/503/504 and 429: another try (through a proxy, another replica) may work.
    bool retryable() const { return status_ == 429 || status_ == 502 || status_ == 503 || status_ == 504; }

private:
    int status_;
    std::string code_, message_;
};

// Could not connect, or the connection failed before a response arrived.
class ConnectError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// {"error": {"code": ..., "message": ...}} -> (code, message); otherwise ("", trimmed body).
std::pair<std::string, std::string> parse_error_body(std::string_view body);

// ---- plain requests -----------------------------------------------------------------------

// GET returning the body of a 200; throws HttpError / ConnectError.
std::string get_body(const Url& url, double timeout_seconds = 30);

// Faces of a texture: GET {origin}/v1/textures/{id}/topology, decoded with Draco.
struct Topology {
    uint32_t vertex_count = 0;
    std::vector<uint32_t> triangles;
    std::string version;   // X-Motex-Version
};
Topology fetch_topology(const Url& any_url_on_server, const std::string& texture_id);

// The basis a weights stream's HELLO names (its url on the server of `any_url_on_server`),
// at `precision` ("exact": lossless, what reconstructs the server's frames; "stored": the
// texture's Draco). Throws HttpError / ConnectError / StreamError.
proto::Basis fetch_basis(const Url& any_url_on_server, const proto::BasisRef& ref,
                         const std::string& precision = "exact");
// For decoders of weights streams: fetches the basis when `hello` needs one `dec` lacks.
void ensure_basis(proto::FrameDecoder& dec, const proto::Hello& hello, const Url& any_url_on_server);

// ---- one streamed GET ---------------------------------------------------------------------

struct StreamCallbacks {
    std::function<void(const proto::Hello& hello)> on_hello;   // typed: proto/hello.h
    std::function<void(const proto::FrameHeader& h, std::span<const uint8_t> draco, size_t message_bytes)> on_frame;
    std::function<void(uint64_t next_index, std::string_view cursor)> on_cursor;
    std::function<void(size_t bytes)> on_bytes;   // every piece received
    std::function<bool()> keep_going;             // polled per piece; false stops the request
};

enum class StreamEnd {
    End,       // END message (see end_reason)
    Error,     // ERROR message (see error_code / error_message)
    Dropped,   // the connection ended or failed before END/ERROR
    Stopped,   // keep_going() returned false
};

struct StreamOutcome {
    StreamEnd how = StreamEnd::Dropped;
    std::string end_reason;   // END: "complete", "shutdown", ...
    nlohmann::json end;       // END payload
    std::string error_code, error_message;
    std::string detail;   // Dropped: why (httplib error)
    uint64_t bytes = 0;
};

// GETs `url` and decodes the body as a motex stream. Throws HttpError (non-200), ConnectError
// (no response at all) and proto::StreamError (a malformed stream: bad magic, version, length).
StreamOutcome read_stream(const Url& url, const StreamCallbacks& cb, double read_timeout_seconds = 10);

// ---- resuming reader ----------------------------------------------------------------------

struct ResumeOptions {
    int max_attempts = 30;                           // consecutive failed reconnects before giving up
    double first_backoff = 0.1, max_backoff = 2.0;   // seconds
    double read_timeout = 10;
    std::function<bool()> keep_going;   // polled often; false ends run() with Stopped
    // Called before each reconnect (attempt >= 1) with why.
    std::function<void(int attempt, const std::string& why)> on_reconnect;
};

// The URL to ask for when resuming: given the last cursor (empty if none arrived yet) and the
// stream index it continues at.
using ResumeUrlFn = std::function<Url(const std::string& cursor, uint64_t next_index)>;

class ResumingStream {
public:
    ResumingStream(Url first, ResumeUrlFn resume, ResumeOptions options);

    // Frames reach cb.on_frame once each, in index order (duplicates after a reconnect are
    // dropped). Returns on END other than shutdown/limit, ERROR, Stopped; reconnects on drops,
    // END shutdown/limit, and retryable HTTP errors. Throws HttpError/ConnectError/StreamError
    // when the first request fails or reconnecting is hopeless.
    StreamOutcome run(const StreamCallbacks& cb);

    const std::optional<uint64_t>& last_index() const { return last_index_; }
    const std::string& cursor() const { return cursor_; }
    uint64_t cursor_next_index() const { return cursor_next_; }
    const std::optional<proto::Hello>& hello() const { return hello_; }   // the last HELLO
    uint64_t reconnects() const { return reconnects_; }
    uint64_t duplicates_dropped() const { return duplicates_; }
    uint64_t frames_missing() const { return missing_; }   // gaps (possible on session streams)

private:
    Url first_;
    ResumeUrlFn resume_;
    ResumeOptions opt_;
    std::optional<uint64_t> last_index_;
    std::string cursor_;
    uint64_t cursor_next_ = 0;
    std::optional<proto::Hello> hello_;
    uint64_t reconnects_ = 0, duplicates_ = 0, missing_ = 0;
};

// Sleeps `seconds` in small steps; returns false early when keep_going() turns false.
bool interruptible_sleep(double seconds, const std::function<bool()>& keep_going);

}   // namespace motex::client
