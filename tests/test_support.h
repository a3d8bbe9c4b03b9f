// Shared helpers for the test suite: temp dirs, the shared data folder, running the built
// binaries. Catch2 2.13 has no SKIP: a test that cannot run here calls `skip()` / `skip_missing()`,
// which ends the process with kSkipExitCode; ctest (SKIP_RETURN_CODE) reports it as skipped,
// never as passed. ctest runs one test case per process, so only that test case ends.
#pragma once
#include <filesystem>
#include <optional>
#include <string>

namespace motex::test {

// The exit code ctest maps to "skipped" (tests/CMakeLists.txt: SKIP_RETURN_CODE).
inline constexpr int kSkipExitCode = 77;

// Prints "SKIPPED: <reason>" and ends the process with kSkipExitCode.
[[noreturn]] void skip(const std::string& reason);
// skip("missing <path>"): scripts/test.sh fails the run if <path> exists after all.
[[noreturn]] void skip_missing(const std::filesystem::path& path);

// The checkout and the build tree, as CMake configured them (the generated test_paths.cpp, so
// that no other test source is compiled with an absolute path: ccache hits in any clone).
const std::filesystem::path& source_dir();
const std::filesystem::path& binary_dir();
const std::filesystem::path& configured_shared_data();
// ../shared/data beside the checkout (the MOTEX_SHARED_DATA environment variable overrides).
std::filesystem::path shared_data_root();

// ../shared/data/<sub> if it exists (MOTEX_SHARED_DATA overrides), else nullopt + WARN.
std::optional<std::filesystem::path> shared_data(const std::string& sub);
// ../shared/data/<sub>, or skip_missing() when it is absent.
std::filesystem::path require_shared_data(const std::string& sub);

// A fresh directory under the build tree, removed when the object dies.
struct TempDir {
    std::filesystem::path path;
    explicit TempDir(const std::string& tag);
    ~TempDir();
    std::filesystem::path operator/(const std::string& s) const { return path / s; }
};

// Path of a built binary ("motex", "motexd").
std::filesystem::path binary(const std::string& name);

// Runs a shell command; returns exit status and captures stdout+stderr.
struct RunResult {
    int status;
    std::string output;
};
RunResult run(const std::string& command);

std::string read_text(const std::filesystem::path& p);

// Lengths of long checks (played walks, sweeps) scaled by MOTEX_TEST_SCALE (0 < scale <= 1,
// default 1). CI's sanitizer phases set 0.25: the same code paths, fewer repetitions.
int scaled(int n);

}   // namespace motex::test

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/offline/build.h"
#include "core/runtime/motion_texture.h"

namespace motex::test {

// Built textures are cached on disk (MOTEX_TEST_CACHE_DIR, else MOTEX_BINARY_DIR/test-cache),
// keyed by `recipe` and by a hash of the builder's sources (core/): every test case is its own
// process, and a sanitizer build spends 5-40 s on one demo build. `build` runs when the entry is
// absent; its result is stored only if this tree's libraries are newer than those sources.
std::vector<uint8_t> cached_mtex(const std::string& recipe, const std::function<std::vector<uint8_t>()>& build);

// A demo animation built into .mtex bytes / an in-memory texture (through cached_mtex).
std::vector<uint8_t> demo_mtex_bytes(const std::string& name, int frames = 0, const BuildParams& params = {});
std::shared_ptr<const MotionTexture> demo_texture(const std::string& name, int frames = 0,
                                                  const BuildParams& params = {});
// An animation file or folder (a shared clip) built with `params`, through cached_mtex.
std::vector<uint8_t> shared_mtex_bytes(const std::filesystem::path& path, const BuildParams& params = {});
// ../shared/data/<sub> built with `params` (skip_missing() when absent).
std::shared_ptr<const MotionTexture> shared_texture(const std::string& sub, const BuildParams& params = {});
// Any sequence built into an in-memory texture (not cached).
std::shared_ptr<const MotionTexture> build_in_memory(const MeshSequence& seq, const BuildParams& params = {});

}   // namespace motex::test
