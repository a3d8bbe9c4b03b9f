// test::skip ends the process with the code ctest reports as "skipped" (never "passed"), and
// prints the reason scripts/check-skips.py reads.
#include <catch2/catch.hpp>

#include "tests/test_support.h"

namespace fs = std::filesystem;
using namespace motex;

// Hidden ("[.]"): not discovered by ctest, run below as a child process.
TEST_CASE("a test that cannot run here", "[.][skip-child]") { test::skip_missing("/nonexistent/motex-skip-probe"); }

TEST_CASE("skip_missing exits 77 with the reason and no pass summary", "[support]") {
    const fs::path self = fs::read_symlink("/proc/self/exe");
    auto r = test::run("'" + self.string() + "' '[skip-child]'");
    CHECK(r.status == test::kSkipExitCode);
    CHECK(r.output.find("SKIPPED: missing /nonexistent/motex-skip-probe\n") != std::string::npos);
    CHECK(r.output.find("All tests passed") == std::string::npos);
}
