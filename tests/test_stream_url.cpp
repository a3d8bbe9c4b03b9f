// The CLI's URL handling (cli/stream_url.cpp): what `motex fetch` and `motex play` accept, how a
// URL names its endpoint, and the errors a user sees for a URL they mistyped.
#include <catch2/catch.hpp>

#include "cli/stream_client.h"

using namespace motex::client;

namespace {
std::string error_of(const std::string& text) {
    try {
        parse_url(text);
    } catch (const UrlError& e) {
        return e.what();
    }
    return "";
}
}   // namespace

TEST_CASE("url: host, port, path and a decoded query") {
    const Url u = parse_url("http://127.0.0.1:8080/v1/textures/flag/frames?n=30&seed=7&cursor=a%2Bb%3D#frag");
    CHECK(u.host == "127.0.0.1");
    CHECK(u.port == 8080);
    CHECK(u.path == "/v1/textures/flag/frames");
    CHECK(u.get("n") == "30");
    CHECK(u.get("cursor") == "a+b=");   // the fragment is dropped, the value decoded
    CHECK(!u.get("fps"));
    CHECK(u.origin() == "http://127.0.0.1:8080");

    const Url bare = parse_url("HTTP://example.org");
    CHECK(bare.port == 80);
    CHECK(bare.path == "/");
    const Url v6 = parse_url("http://[::1]:9000/v1/textures/x");
    CHECK(v6.host == "::1");
    CHECK(v6.port == 9000);
}

TEST_CASE("url: set, erase and target() re-encode the query") {
    Url u = parse_url("http://h:1/v1/textures/flag/stream?seed=1&fps=30");
    u.set("seed", "2");
    u.set("cursor", "x y&z");
    u.erase("fps");
    CHECK(u.get("seed") == "2");
    CHECK(!u.get("fps"));
    const Url back = parse_url(u.str());
    CHECK(back.get("cursor") == "x y&z");
    CHECK(back.query.size() == 2);
}

TEST_CASE("url: a mistyped URL is an error that says what is wrong") {
    CHECK_THAT(error_of("127.0.0.1:8080/v1"), Catch::Contains("expected http://HOST"));
    CHECK_THAT(error_of("https://h/v1"), Catch::Contains("https is not supported"));
    CHECK_THAT(error_of("ftp://h/v1"), Catch::Contains("unsupported scheme 'ftp'"));
    CHECK_THAT(error_of("http://user@h/v1"), Catch::Contains("user info"));
    CHECK_THAT(error_of("http://[::1/v1"), Catch::Contains("unclosed '['"));
    CHECK_THAT(error_of("http://[::1]x/v1"), Catch::Contains("junk after"));
    CHECK_THAT(error_of("http:///v1"), Catch::Contains("no host"));
    CHECK_THAT(error_of("http://h:80a/"), Catch::Contains("is not a number"));
    CHECK_THAT(error_of("http://h:123456/"), Catch::Contains("is not a number"));
    CHECK_THAT(error_of("http://h:0/"), Catch::Contains("out of range"));
    CHECK_THAT(error_of("http://h:65536/"), Catch::Contains("out of range"));
    CHECK(error_of("http://h:65535/").empty());
}

TEST_CASE("url: classify names the endpoint, with_endpoint swaps it") {
    CHECK(classify(parse_url("http://h/v1/textures/flag")).kind == Endpoint::Texture);
    CHECK(classify(parse_url("http://h/v1/textures/flag/")).kind == Endpoint::Texture);
    const Target frames = classify(parse_url("http://h/v1/textures/a%20b/frames?n=3"));
    CHECK(frames.kind == Endpoint::TextureFrames);
    CHECK(frames.texture == "a b");
    CHECK(classify(parse_url("http://h/v1/textures/flag/stream")).kind == Endpoint::TextureStream);
    const Target s = classify(parse_url("http://h/v1/sessions/S1/stream"));
    CHECK(s.kind == Endpoint::SessionStream);
    CHECK(s.session == "S1");
    CHECK(classify(parse_url("http://h/v1/sessions/S1/frames")).kind == Endpoint::SessionFrames);
    CHECK(classify(parse_url("http://h/v1/sessions/S1")).kind == Endpoint::Other);
    CHECK(classify(parse_url("http://h/v2/textures/flag")).kind == Endpoint::Other);
    CHECK(classify(parse_url("http://h/v1/textures/flag/heatmap")).kind == Endpoint::Other);

    CHECK(with_endpoint("/v1/textures/flag", "frames") == "/v1/textures/flag/frames");
    CHECK(with_endpoint("/v1/textures/flag/stream/", "frames") == "/v1/textures/flag/frames");
    CHECK(with_endpoint("/v1/sessions/S1/frames", "stream") == "/v1/sessions/S1/stream");
}
