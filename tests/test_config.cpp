// motexd's command line (server/config.h): every flag has its MOTEXD_<NAME> variable, flags win
// over the environment, and the positive settings refuse 0.
#include <catch2/catch.hpp>
#include <CLI/CLI.hpp>
#include <cctype>
#include <cstdlib>
#include <string>
#include <vector>

#include "server/config.h"

using motex::server::Config;

namespace {

// Parses `args` (after the program name) into a fresh Config; throws CLI::ParseError.
Config parse(std::vector<std::string> args) {
    CLI::App app;
    Config c;
    motex::server::add_options(app, c);
    std::vector<const char*> argv = {"motexd"};
    for (const auto& a : args) argv.push_back(a.c_str());
    app.parse(int(argv.size()), argv.data());
    return c;
}

// Sets an environment variable for one scope.
struct ScopedEnv {
    std::string name;
    ScopedEnv(std::string n, const std::string& value) : name(std::move(n)) { setenv(name.c_str(), value.c_str(), 1); }
    ~ScopedEnv() { unsetenv(name.c_str()); }
};

}   // namespace

TEST_CASE("every motexd flag reads MOTEXD_ and its name in capitals, dashes as underscores", "[config]") {
    CLI::App app;
    Config c;
    motex::server::add_options(app, c);
    size_t flags = 0;
    for (const CLI::Option* o : app.get_options()) {
        if (o->get_lnames().empty() || o->get_lnames()[0] == "help") continue;
        std::string expected = "MOTEXD_";
        for (char ch : o->get_lnames()[0]) expected += ch == '-' ? '_' : char(std::toupper((unsigned char)ch));
        CHECK(o->get_envname() == expected);
        ++flags;
    }
    CHECK(flags > 40);
}

TEST_CASE("a motexd setting comes from its variable unless the flag is given", "[config]") {
    ScopedEnv lib("MOTEXD_LIBRARY", "/tmp/lib");
    ScopedEnv frames("MOTEXD_MAX_FRAMES", "77");
    ScopedEnv glb("MOTEXD_MAX_GLB_BYTES", "4096");
    ScopedEnv demo("MOTEXD_DEMO", "1");
    Config c = parse({"--max-glb-bytes", "8192"});
    CHECK(c.library_dir == "/tmp/lib");
    CHECK(c.max_frames == 77);
    CHECK(c.max_glb_bytes == 8192);
    CHECK(c.demo);
    CHECK(c.port == Config{}.port);
}

TEST_CASE("motexd's worker pool is small with pacers, thread-per-connection without", "[config]") {
    CHECK(worker_threads(parse({"--library", "x", "--pacers", "2"})) == 64);
    CHECK(worker_threads(parse({"--library", "x", "--pacers", "0"})) == 1100);
    CHECK(worker_threads(parse({"--library", "x", "--pacers", "0", "--threads", "8"})) == 8);
    CHECK(worker_threads(parse({"--library", "x", "--threads", "0"})) == 64);   // 0: the default
}

TEST_CASE("motexd refuses 0 for a positive setting, a missing --library and a bad --cors-origins", "[config]") {
    CHECK_THROWS_AS(parse({"--library", "x", "--max-frames", "0"}), CLI::ValidationError);
    {
        ScopedEnv env("MOTEXD_MAX_HEADER_COUNT", "0");
        CHECK_THROWS_AS(parse({"--library", "x"}), CLI::ValidationError);
    }
    CHECK_THROWS_AS(parse({}), CLI::RequiredError);
    CHECK_THROWS_AS(parse({"--library", "x", "--cors-origins", "not an origin"}), CLI::ValidationError);
    // 0 is a setting of its own where the help says so.
    CHECK(parse({"--library", "x", "--max-active-writers", "0"}).max_active_writers == 0);
    CHECK(parse({"--library", "x", "--build-threads", "0"}).build_threads == 0);
    CHECK(parse({"--library", "x", "--body-lowat-kb", "0"}).body_lowat_kb == 0);
    CHECK(parse({"--library", "x"}).body_lowat_kb == 128);
    CHECK(parse({"--library", "x"}).recorded_bodies_bytes == size_t(64) << 20);
    CHECK(parse({"--library", "x", "--recorded-bodies-bytes", "0"}).recorded_bodies_bytes == 0);
    CHECK_THROWS_AS(parse({"--library", "x", "--body-lowat-kb", "65537"}), CLI::ValidationError);
}
