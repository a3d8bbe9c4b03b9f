// tests/support/motexd_process.h, the process control the server tests and bench_load share:
// the child's environment and log, exit statuses, a motexd that fails at start, and a stop.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>

#include "tests/support/motexd_process.h"
#include "tests/test_support.h"

using namespace motex;
using support::MotexdProcess;
using support::ProcessError;
using support::Spawn;

TEST_CASE("a spawned child gets the extra environment over the inherited one") {
    test::TempDir dir("process-env");
    ::setenv("MOTEX_PROCESS_TEST", "inherited", 1);
    const auto log = dir / "env.log";
    CHECK(support::run_to_exit({{"/bin/sh", "-c", "echo $MOTEX_PROCESS_TEST; echo $MOTEX_PROCESS_OTHER"},
                                log,
                                false,
                                {"MOTEX_PROCESS_TEST=given", "MOTEX_PROCESS_OTHER=also"}}) == 0);
    CHECK(support::read_log(log) == "given\nalso\n");
    // Without extra entries the inherited value stays.
    CHECK(support::run_to_exit({{"/bin/sh", "-c", "echo $MOTEX_PROCESS_TEST"}, log, false, {}}) == 0);
    CHECK(support::read_log(log) == "inherited\n");
    ::unsetenv("MOTEX_PROCESS_TEST");
}

TEST_CASE("a child's log is truncated or appended, and its exit status reported") {
    test::TempDir dir("process-log");
    const auto log = dir / "run.log";
    std::ofstream(log) << "old\n";
    CHECK(support::run_to_exit({{"/bin/sh", "-c", "echo one >&2; exit 3"}, log, false, {}}) == 3);
    CHECK(support::read_log(log) == "one\n");   // stderr goes to the log too
    CHECK(support::run_to_exit({{"/bin/sh", "-c", "echo two; kill -9 $$"}, log, true, {}}) == 128 + 9);
    CHECK(support::read_log(log) == "one\ntwo\n");
    CHECK(support::run_to_exit({{(dir / "no-such-program").string()}, log, true, {}}) == 127);
}

TEST_CASE("a motexd that exits at start is reported with its log") {
    test::TempDir dir("process-bad");
    MotexdProcess p;
    const auto port_file = dir / "port";
    try {
        // No --library: motexd rejects its command line.
        p.start({{test::binary("motexd").string(), "--port", "0", "--port-file", port_file.string()},
                 dir / "motexd.log",
                 false,
                 {}},
                port_file, 30);
        FAIL("start returned");
    } catch (const ProcessError& e) {
        const std::string what = e.what();
        CHECK(what.find("motexd exited during startup") != std::string::npos);
        CHECK(what.find("--library is required") != std::string::npos);   // motexd's own message, from the log
    }
    CHECK(p.pid() == -1);
    CHECK(p.stop() > 0);   // nothing to stop: the status it exited with
}

TEST_CASE("a started motexd is ready on its reported port and stops cleanly on SIGTERM") {
    test::TempDir dir("process-ok");
    std::filesystem::create_directories(dir / "lib");
    MotexdProcess p;
    const auto port_file = dir / "port";
    p.start({{test::binary("motexd").string(), "--library", (dir / "lib").string(), "--port", "0", "--port-file",
              port_file.string(), "--threads", "8"},
             dir / "motexd.log",
             false,
             {}},
            port_file, 30);
    REQUIRE(p.port() > 0);
    REQUIRE(p.pid() > 0);
    httplib::Client c("127.0.0.1", p.port());
    auto r = c.Get("/readyz");
    REQUIRE(r);
    CHECK(r->status == 200);
    CHECK(p.stop() == 0);
    CHECK(p.pid() == -1);
    CHECK(p.stop() == 0);   // a second stop returns the first one's status
}
