// --cors-origins (server/cors.h): a real motexd answering raw HTTP requests that carry an Origin,
// as a browser on another origin sends them. Also: CORS never lets a write past the token.
#include <catch2/catch.hpp>

#include <cstdlib>

#include "server/cors.h"
#include "tests/raw_http.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;

namespace {

const std::string kToken = "cors-token";
const std::string kPage = "http://127.0.0.1:7001";   // the page's origin (never opened: only named)

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-cors", kToken) {}
    std::vector<std::string> args(const std::string& origins) const {
        return origins.empty() ? auth() : auth({"--cors-origins", origins});
    }
};

// One request on a fresh connection (Connection: close), answer parsed.
RawResponse ask(const Motexd& d, const std::string& method, const std::string& path,
                const std::string& extra_headers = "") {
    RawConn c(d.port());
    REQUIRE(c.ok());
    REQUIRE(
        c.send(method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n" + extra_headers + "\r\n"));
    return parse_raw(c.read_all());
}

std::string origin(const std::string& o) { return "Origin: " + o + "\r\n"; }

}   // namespace

TEST_CASE("cors: policy parsing — lists, *, normalisation and typos") {
    using server::CorsPolicy;
    CHECK_FALSE(CorsPolicy::parse("").enabled());
    CHECK_FALSE(CorsPolicy::parse("  ").enabled());
    auto p = CorsPolicy::parse(" http://a.example ,HTTPS://B.example:8443/");
    CHECK(p.enabled());
    CHECK(p.allows("http://a.example"));
    CHECK(p.allows("https://b.example:8443"));
    CHECK_FALSE(p.allows("http://a.example:80"));   // another origin as the browser serializes it
    CHECK_FALSE(p.allows("http://evil.example"));
    CHECK_FALSE(p.allows(""));
    auto any = CorsPolicy::parse("http://a.example,*");
    CHECK(any.allows("http://whatever:1"));
    CHECK(any.headers_for("http://whatever:1").size() > 1);
    CHECK_THROWS_AS(CorsPolicy::parse("a.example"), std::invalid_argument);              // no scheme
    CHECK_THROWS_AS(CorsPolicy::parse("http://a.example/app"), std::invalid_argument);   // a path
    CHECK_THROWS_AS(CorsPolicy::parse("http://a,,http://b"), std::invalid_argument);     // empty item
    CHECK_THROWS_AS(CorsPolicy::parse("http://"), std::invalid_argument);
}

TEST_CASE("cors: motexd refuses a bad --cors-origins at start") {
    Fixture f;
    const std::string cmd = binary("motexd").string() + " --library " + f.lib.string() +
        " --port 0 --cors-origins 'example.com/x' > " + (f.dir / "out.txt").string() + " 2>&1";
    int rc = std::system(cmd.c_str());
    CHECK(rc != 0);
    CHECK_THAT(read_text(f.dir / "out.txt"), Catch::Contains("is not an origin"));
}

TEST_CASE("cors: off by default — no CORS fields, a preflight is still 404") {
    Fixture f;
    Motexd d(f.lib, f.args(""));
    auto r = ask(d, "GET", "/v1/textures", origin(kPage));
    CHECK(r.status == 200);
    CHECK(r.header("Access-Control-Allow-Origin").empty());
    CHECK(r.header("Vary").empty());
    auto pre = ask(d, "OPTIONS", "/v1/textures", origin(kPage) + "Access-Control-Request-Method: GET\r\n");
    CHECK(pre.status == 404);
    CHECK(pre.header("Access-Control-Allow-Origin").empty());
}

TEST_CASE("cors: a listed origin reads /v1 — lists, streams, errors — and its preflight is 204") {
    Fixture f;
    Motexd d(f.lib, f.args("http://other.example, " + kPage));
    for (std::string path :
         {"/v1/textures", "/v1/textures/flag/frames?n=3&seed=1", "/v1/textures/flag/topology", "/v1/textures/nope"}) {
        INFO(path);
        auto r = ask(d, "GET", path, origin(kPage));
        CHECK(r.header("Access-Control-Allow-Origin") == kPage);   // the request's own origin, not the list
        CHECK(r.header("Vary") == "Origin");
        auto exposed = r.header("Access-Control-Expose-Headers");
        for (const char* h : {"X-Motex-Seed", "X-Motex-Version", "X-Motex-Cursor", "X-Motex-Next-Index",
                              "X-Motex-Start-Index", "X-Request-Id", "ETag"})
            CHECK_THAT(exposed, Catch::Contains(h));
    }
    // The X-Motex-* fields a frames body carries are the ones exposed.
    auto frames = ask(d, "GET", "/v1/textures/flag/frames?n=3&seed=1", origin(kPage));
    CHECK(frames.status == 200);
    CHECK(frames.header("X-Motex-Seed") == "1");
    CHECK(ask(d, "GET", "/v1/textures/nope", origin(kPage)).status == 404);
    auto head = ask(d, "HEAD", "/v1/textures", origin(kPage));
    CHECK(head.header("Access-Control-Allow-Origin") == kPage);

    auto pre = ask(d, "OPTIONS", "/v1/sessions",
                   origin(kPage) +
                       "Access-Control-Request-Method: POST\r\n"
                       "Access-Control-Request-Headers: content-type, authorization\r\n");
    CHECK(pre.status == 204);
    CHECK(pre.header("Access-Control-Allow-Origin") == kPage);
    CHECK_THAT(pre.header("Access-Control-Allow-Methods"), Catch::Contains("POST") && Catch::Contains("DELETE"));
    auto allowed = pre.header("Access-Control-Allow-Headers");
    for (const char* h : {"Authorization", "Content-Type", "Range"}) CHECK_THAT(allowed, Catch::Contains(h));
    CHECK(std::stoi(pre.header("Access-Control-Max-Age")) > 0);
    CHECK(pre.body.empty());
    // Non-/v1 paths are not part of the API: no CORS fields there.
    CHECK(ask(d, "GET", "/healthz", origin(kPage)).header("Access-Control-Allow-Origin").empty());
}

TEST_CASE("cors: * answers any origin with *") {
    Fixture f;
    Motexd d(f.lib, f.args("*"));
    auto r = ask(d, "GET", "/v1/textures/flag", origin("http://anyone.example:1234"));
    CHECK(r.status == 200);
    CHECK(r.header("Access-Control-Allow-Origin") == "*");
    CHECK(r.header("Vary") == "Origin");
    auto pre = ask(d, "OPTIONS", "/v1/textures/flag/stream",
                   origin("http://anyone.example:1234") + "Access-Control-Request-Method: GET\r\n");
    CHECK(pre.status == 204);
    CHECK(pre.header("Access-Control-Allow-Origin") == "*");
    // A request without Origin (not a browser's cross-origin one) is answered as before.
    auto plain = ask(d, "GET", "/v1/textures");
    CHECK(plain.status == 200);
    CHECK(plain.header("Access-Control-Allow-Origin").empty());
}

TEST_CASE("cors: an unlisted origin gets no Allow-Origin, and its preflight is 403 with a JSON error") {
    Fixture f;
    Motexd d(f.lib, f.args(kPage));
    auto r = ask(d, "GET", "/v1/textures", origin("http://evil.example"));
    CHECK(r.status == 200);   // the answer itself is public; the browser just may not read it
    CHECK(r.header("Access-Control-Allow-Origin").empty());
    CHECK(r.header("Access-Control-Expose-Headers").empty());
    CHECK(r.header("Vary") == "Origin");
    auto pre =
        ask(d, "OPTIONS", "/v1/textures", origin("http://evil.example") + "Access-Control-Request-Method: GET\r\n");
    CHECK(pre.status == 403);
    CHECK(pre.header("Access-Control-Allow-Origin").empty());
    CHECK_THAT(pre.header("Content-Type"), Catch::Contains("application/json"));
    auto j = nlohmann::json::parse(pre.body);
    CHECK(j["error"]["code"] == "origin_not_allowed");
    // A preflight without Origin is not one: 403 too, never a crash.
    CHECK(ask(d, "OPTIONS", "/v1/textures").status == 403);
}

TEST_CASE("cors: writes still need the token — a preflight passes, the write without a token is 401") {
    Fixture f;
    Motexd d(f.lib, f.args(kPage));
    auto pre = ask(d, "OPTIONS", "/v1/textures/flag", origin(kPage) + "Access-Control-Request-Method: DELETE\r\n");
    CHECK(pre.status == 204);
    auto del = ask(d, "DELETE", "/v1/textures/flag", origin(kPage));
    CHECK(del.status == 401);
    CHECK(del.header("Access-Control-Allow-Origin") == kPage);   // so the page can read why
    CHECK(ask(d, "GET", "/v1/textures/flag").status == 200);     // still there
    auto wrong = ask(d, "DELETE", "/v1/textures/flag", origin(kPage) + "Authorization: Bearer nope\r\n");
    CHECK(wrong.status == 401);
    auto put = ask(d, "PUT", "/v1/textures/new", origin(kPage) + "Content-Length: 0\r\n");
    CHECK(put.status == 401);
    auto ok = ask(d, "DELETE", "/v1/textures/flag", origin(kPage) + "Authorization: Bearer " + kToken + "\r\n");
    CHECK(ok.status / 100 == 2);
    CHECK(ask(d, "GET", "/v1/textures/flag").status == 404);
}
