// /metrics of a real motexd after real traffic: the per-route duration histograms, the live
// frame lateness histogram, build info, process_* metrics, and `promtool check metrics`.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <ctime>
#include <regex>

#include "tests/raw_http.h"
#include "tests/server_harness.h"

using namespace motex;
using namespace motex::test;

namespace {

struct Fixture : ServerLibrary {
    Fixture() : ServerLibrary("server-metrics") {}
};

// Every sample of a scrape: "name{labels}" -> value.
std::map<std::string, double> scrape(const Motexd& d, std::string* text = nullptr) {
    auto c = d.client();
    auto r = c.Get("/metrics");
    REQUIRE(r);
    REQUIRE(r->status == 200);
    if (text) *text = r->body;
    std::map<std::string, double> m;
    std::istringstream in(r->body);
    for (std::string line; std::getline(in, line);) {
        if (line.empty() || line[0] == '#') continue;
        auto sp = line.rfind(' ');
        m[line.substr(0, sp)] = std::stod(line.substr(sp + 1));
    }
    return m;
}

double value(const std::map<std::string, double>& m, const std::string& key) {
    auto it = m.find(key);
    return it == m.end() ? 0 : it->second;
}

// The buckets of one series, in the order rendered (le ascending), and its _count.
void check_cumulative(const std::string& text, const std::string& name, const std::string& labels) {
    std::istringstream in(text);
    std::vector<double> buckets;
    double count = -1;
    const std::string bucket_prefix = name + "_bucket{" + labels + (labels.empty() ? "" : ",") + "le=";
    const std::string count_key = name + "_count" + (labels.empty() ? "" : "{" + labels + "}") + " ";
    bool inf = false;
    for (std::string line; std::getline(in, line);) {
        if (line.rfind(bucket_prefix, 0) == 0) {
            buckets.push_back(std::stod(line.substr(line.rfind(' ') + 1)));
            inf = line.find("le=\"+Inf\"") != std::string::npos;
        } else if (line.rfind(count_key, 0) == 0) {
            count = std::stod(line.substr(count_key.size()));
        }
    }
    INFO(name << "{" << labels << "}");
    REQUIRE(buckets.size() >= 2);
    CHECK(inf);   // the last bucket is +Inf
    for (size_t i = 1; i < buckets.size(); ++i) CHECK(buckets[i] >= buckets[i - 1]);
    CHECK(buckets.back() == count);
}

}   // namespace

TEST_CASE("metrics: request durations by route pattern and status class, buckets cumulative") {
    Fixture fx;
    Motexd d(fx.lib);
    const std::string ok = R"(method="GET",route="/v1/textures/{id}",status_class="2xx")";
    const std::string missing = R"(method="GET",route="/v1/textures/{id}",status_class="4xx")";
    const std::string frames = R"(method="GET",route="/v1/textures/{id}/frames",status_class="2xx")";
    const std::string name = "motexd_http_request_duration_seconds";
    auto before = scrape(d);
    auto c = d.client();
    for (int i = 0; i < 3; ++i) REQUIRE(c.Get("/v1/textures/flag")->status == 200);
    REQUIRE(c.Get("/v1/textures/nope")->status == 404);
    REQUIRE(c.Get("/v1/textures/nope2")->status == 404);
    REQUIRE(read_stream(c, "/v1/textures/flag/frames?n=20").status == 200);
    // No route takes it (a GET could be the viewer's static files, "/{file}", when web/dist is built).
    REQUIRE(c.Post("/no/such/endpoint", "x", "text/plain")->status == 404);
    // A request is observed by the logger after its answer is written, so the last one can still
    // be on its way into the histogram when the scrape's connection is served; a frames body a
    // pacer finished is observed there, when it ends: wait for both.
    std::string text;
    std::map<std::string, double> after;
    for (int i = 0; i < 200; ++i) {
        after = scrape(d, &text);
        if (value(after, name + R"(_count{method="any",route="unmatched",status_class="4xx"})") >= 1 &&
            value(after, name + "_count{" + frames + "}") >= 1)
            break;
        std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    CHECK(value(after, name + "_count{" + ok + "}") - value(before, name + "_count{" + ok + "}") == 3);
    CHECK(value(after, name + "_count{" + missing + "}") - value(before, name + "_count{" + missing + "}") == 2);
    CHECK(value(after, name + "_count{" + frames + "}") == 1);
    CHECK(value(after, name + R"(_count{method="any",route="unmatched",status_class="4xx"})") == 1);
    CHECK(value(after, name + "_sum{" + ok + "}") > 0);
    check_cumulative(text, name, ok);
    check_cumulative(text, name, missing);
    check_cumulative(text, name, frames);
    // The label is the pattern, never the raw path (a bounded label set).
    CHECK(text.find("route=\"/v1/textures/flag") == std::string::npos);
    CHECK(text.find("route=\"/v1/textures/nope") == std::string::npos);
    CHECK(value(after, R"(motexd_requests_total{code="404"})") >= 3);
}

// One connection: a good request, then a request line httplib rejects (400) without routing it,
// so no handler marks its route or gives it an id.
TEST_CASE("metrics: a request refused before routing counts as unmatched and gets its own request id") {
    Fixture fx;
    Motexd d(fx.lib);
    std::string answer;
    {
        RawConn conn(d.port());
        REQUIRE(conn.ok());
        REQUIRE(conn.send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\nGARBAGE\r\n\r\n"));
        answer = conn.read_all(5000);
    }
    INFO(answer);
    REQUIRE(answer.find("400") != std::string::npos);
    auto m = scrape(d);
    const std::string name = "motexd_http_request_duration_seconds_count";
    CHECK(value(m, name + R"({method="GET",route="/healthz",status_class="2xx"})") == 1);
    CHECK(value(m, name + R"({method="GET",route="/healthz",status_class="4xx"})") == 0);
    CHECK(value(m, name + R"({method="any",route="unmatched",status_class="4xx"})") == 1);
    CHECK(value(m, R"(motexd_requests_total{code="400"})") == 1);

    // Both answers carry an X-Request-Id, not the same one, and the log names each once.
    std::vector<std::string> ids;
    for (size_t at = 0; (at = answer.find("X-Request-Id: ", at)) != std::string::npos;) {
        at += 14;
        ids.push_back(answer.substr(at, answer.find("\r\n", at) - at));
    }
    REQUIRE(ids.size() == 2);
    CHECK(ids[0] != ids[1]);
    const std::string log = d.log();
    INFO(log);
    CHECK(log.find("req=" + ids[0] + " GET /healthz 200") != std::string::npos);
    CHECK(log.find("req=" + ids[1] + " ") != std::string::npos);
    CHECK(log.find("req=" + ids[0] + " ", log.find("req=" + ids[0] + " ") + 1) == std::string::npos);
}

TEST_CASE("metrics: live streams observe each frame's lateness") {
    Fixture fx;
    Motexd d(fx.lib);
    CHECK(value(scrape(d), "motexd_stream_frame_lateness_seconds_count") == 0);
    auto c = d.client();
    auto r = read_stream(c, "/v1/textures/flag/stream?fps=120",
                         [](const StreamResult& s) { return s.frames().size() >= 20; });
    REQUIRE(r.frames().size() >= 20);
    // The stream's end is noticed by its writer at the next frame: wait for it, no timing asserted.
    std::string text;
    std::map<std::string, double> m;
    for (int i = 0; i < 500; ++i) {
        m = scrape(d, &text);
        if (value(m, "motexd_streams_active") == 0) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    CHECK(value(m, "motexd_stream_frame_lateness_seconds_count") >= 19);
    check_cumulative(text, "motexd_stream_frame_lateness_seconds", "");
    // frames?n=N is not paced: no lateness.
    const double live = value(m, "motexd_stream_frame_lateness_seconds_count");
    REQUIRE(read_stream(c, "/v1/textures/flag/frames?n=50").status == 200);
    CHECK(value(scrape(d), "motexd_stream_frame_lateness_seconds_count") == live);
}

TEST_CASE("metrics: build info, process_* from /proc/self, Prometheus names") {
    Fixture fx;
    Motexd d(fx.lib);
    REQUIRE(read_stream(*std::make_unique<httplib::Client>(d.client()), "/v1/textures/flag/frames?n=10").status == 200);
    // The sending thread counts a body's bytes after they leave: the client can be first.
    REQUIRE(d.metric_reaching("motexd_sent_bytes_total", 1) > 0);
    std::string text;
    auto m = scrape(d, &text);
    std::smatch info;
    REQUIRE(
        std::regex_search(text, info, std::regex(R"re(motexd_build_info\{version="([^"]+)",commit="([^"]+)"\} 1)re")));
    CHECK(std::regex_match(info[1].str(), std::regex("[0-9]+\\.[0-9]+\\.[0-9]+")));   // CMake's project version
    CHECK(std::regex_match(info[2].str(), std::regex("[0-9a-f]{7,40}|unknown")));
    CHECK(value(m, "process_resident_memory_bytes") > 1e6);
    CHECK(value(m, "process_virtual_memory_bytes") >= value(m, "process_resident_memory_bytes"));
    CHECK(value(m, "process_cpu_seconds_total") > 0);
    CHECK(value(m, "process_open_fds") >= 3);
    CHECK(value(m, "process_max_fds") >= value(m, "process_open_fds"));
    const double now = double(std::time(nullptr));
    CHECK(value(m, "process_start_time_seconds") > now - 600);
    CHECK(value(m, "process_start_time_seconds") <= now + 2);
    CHECK(value(m, "motexd_sent_bytes_total") > 0);
    CHECK(text.find("bytes_sent") == std::string::npos);   // renamed: unit before _total
}

TEST_CASE("metrics: promtool check metrics accepts a scrape after traffic") {
    std::string promtool;
    if (const char* p = std::getenv("MOTEX_PROMTOOL")) promtool = p;
    if (promtool.empty())
        for (const char* p : {"/usr/local/bin/promtool", "/usr/bin/promtool"})
            if (fs::exists(p)) promtool = p;
    if (promtool.empty()) skip_missing("/usr/local/bin/promtool");   // scripts/install-deps.sh puts it there
    Fixture fx;
    Motexd d(fx.lib);
    auto c = d.client();
    REQUIRE(c.Get("/v1/textures")->status == 200);
    REQUIRE(c.Get("/v1/textures/nope")->status == 404);
    REQUIRE(read_stream(c, "/v1/textures/flag/frames?n=30").status == 200);
    read_stream(c, "/v1/textures/flag/stream?fps=120", [](const StreamResult& s) { return s.frames().size() >= 5; });
    std::string text;
    scrape(d, &text);
    const fs::path file = fx.dir / "metrics.txt";
    std::ofstream(file) << text;
    auto r = run("'" + promtool + "' check metrics < '" + file.string() + "'");
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(r.output.find("error") == std::string::npos);
}
