#include "tests/test_support.h"

#include <catch2/catch.hpp>
#include <array>
#include <atomic>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace motex::test {

void skip(const std::string& reason) {
    std::fflush(stderr);
    std::printf("SKIPPED: %s\n", reason.c_str());
    std::fflush(stdout);
    std::_Exit(kSkipExitCode);   // no Catch2 summary: it would count the test as passed
}

void skip_missing(const fs::path& path) { skip("missing " + path.string()); }

static fs::path shared_path(const std::string& sub) {
    const char* env = std::getenv("MOTEX_SHARED_DATA");
    fs::path root = env ? fs::path(env) : fs::path(MOTEX_SHARED_DATA);
    return root / sub;
}

std::optional<fs::path> shared_data(const std::string& sub) {
    fs::path p = shared_path(sub);
    if (!fs::exists(p)) {
        WARN("skipped: " << p.string() << " is absent");
        return std::nullopt;
    }
    return p;
}

fs::path require_shared_data(const std::string& sub) {
    fs::path p = shared_path(sub);
    if (!fs::exists(p)) skip_missing(p);
    return p;
}

TempDir::TempDir(const std::string& tag) {
    static std::atomic<int> counter{0};
    path = fs::path(MOTEX_BINARY_DIR) / "test-tmp" /
        (tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
}

TempDir::~TempDir() {
    std::error_code ec;
    if (!std::getenv("MOTEX_KEEP_TEST_FILES")) fs::remove_all(path, ec);
}

fs::path binary(const std::string& name) {
    for (const char* sub : {"cli", "server", "."}) {
        fs::path p = fs::path(MOTEX_BINARY_DIR) / sub / name;
        if (fs::exists(p)) return p;
    }
    return fs::path(MOTEX_BINARY_DIR) / name;
}

RunResult run(const std::string& command) {
    std::string full = command + " 2>&1";
    FILE* f = ::popen(full.c_str(), "r");
    if (!f) return {-1, "popen failed"};
    std::string out;
    std::array<char, 4096> buf;
    size_t n;
    while ((n = fread(buf.data(), 1, buf.size(), f)) > 0) out.append(buf.data(), n);
    int st = ::pclose(f);
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

int scaled(int n) {
    const char* env = std::getenv("MOTEX_TEST_SCALE");
    double f = env ? std::atof(env) : 1.0;
    if (!(f > 0) || f > 1) f = 1.0;
    return std::max(1, int(n * f));
}

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

}   // namespace motex::test

#include <map>
#include <mutex>

#include "core/tools/demo.h"

namespace motex::test {

std::shared_ptr<const MotionTexture> build_in_memory(const MeshSequence& seq, const BuildParams& params) {
    return MotionTexture::from_bytes(serialize_mtex(build_texture(seq, params)), seq.name + ".mtex");
}

std::shared_ptr<const MotionTexture> demo_texture(const std::string& name, int frames, const BuildParams& params) {
    static std::mutex m;
    static std::map<std::string, std::shared_ptr<const MotionTexture>> cache;
    const std::string key = name + "/" + std::to_string(frames) + "/" + to_json(params).dump();
    std::lock_guard lock(m);
    auto& slot = cache[key];
    if (!slot) slot = build_in_memory(make_demo(name, frames), params);
    return slot;
}

}   // namespace motex::test
