// Shared helpers for the test suite: temp dirs, the shared data folder, running the built
// binaries. Catch2 2.13 has no SKIP: tests that need ../shared/data call `shared_data()` and
// return early (with a WARN) when it is absent.
#pragma once
#include <filesystem>
#include <optional>
#include <string>

namespace motex::test {

// ../shared/data/<sub> if it exists (MOTEX_SHARED_DATA overrides), else nullopt + WARN.
std::optional<std::filesystem::path> shared_data(const std::string& sub);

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
struct RunResult { int status; std::string output; };
RunResult run(const std::string& command);

std::string read_text(const std::filesystem::path& p);

}  // namespace motex::test

#include <memory>

#include "core/build.h"
#include "core/motion_texture.h"

namespace motex::test {

// A demo animation built into an in-memory texture (cached per name/frames within a test binary).
std::shared_ptr<const MotionTexture> demo_texture(const std::string& name, int frames = 0,
                                                  const BuildParams& params = {});
// Any sequence built into an in-memory texture.
std::shared_ptr<const MotionTexture> build_in_memory(const MeshSequence& seq, const BuildParams& params = {});

}  // namespace motex::test
