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

fs::path shared_data_root() {
    const char* env = std::getenv("MOTEX_SHARED_DATA");
    return env ? fs::path(env) : configured_shared_data();
}

static fs::path shared_path(const std::string& sub) { return shared_data_root() / sub; }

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
    path = binary_dir() / "test-tmp" / (tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
}

TempDir::~TempDir() {
    std::error_code ec;
    if (!std::getenv("MOTEX_KEEP_TEST_FILES")) fs::remove_all(path, ec);
}

fs::path binary(const std::string& name) {
    for (const char* sub : {"cli", "server", "."}) {
        fs::path p = binary_dir() / sub / name;
        if (fs::exists(p)) return p;
    }
    return binary_dir() / name;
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

#include <fcntl.h>
#include <map>
#include <mutex>
#include <sys/file.h>

#include "core/io/load_animation.h"
#include "core/offline/mtex_file.h"
#include "core/tools/demo.h"

namespace motex::test {

namespace {

// What built the cached textures: a hash of every file of the builder's sources (core/), so a
// texture built by one build tree serves another of the same sources (CI's sanitizer runs reuse
// the Release run's, MOTEX_TEST_CACHE_DIR). An entry is only written by a tree whose newest
// library is newer than every source (an unbuilt edit must not be cached under its sources' name;
// a library none of whose inputs changed is not rebuilt, hence the newest, not the oldest).
struct BuilderStamp {
    std::string hash;   // empty: no caching (a library is not where a CMake build puts it)
    bool fresh = false;
};

const BuilderStamp& builder_stamp() {
    static const BuilderStamp stamp = [] {
        BuilderStamp b;
        std::error_code ec;
        std::vector<fs::path> files;
        for (const auto& e : fs::recursive_directory_iterator(source_dir() / "core", ec))
            if (e.is_regular_file(ec)) files.push_back(e.path());
        if (ec || files.empty()) return b;
        std::sort(files.begin(), files.end());
        uint64_t h = 1469598103934665603ull;   // FNV-1a over names and contents
        const auto mix = [&h](const std::string& bytes) {
            for (const unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
        };
        fs::file_time_type newest_source{};
        for (const auto& f : files) {
            mix(fs::relative(f, source_dir(), ec).string());
            mix(std::string(1, '\0') + read_text(f) + std::string(1, '\0'));
            newest_source = std::max(newest_source, fs::last_write_time(f, ec));
        }
        fs::file_time_type newest_lib{};
        for (const char* lib : {"offline", "tools", "io", "format", "runtime"}) {
            const fs::path p = binary_dir() / "core" / ("libmotex_" + std::string(lib) + ".a");
            const auto time = fs::last_write_time(p, ec);
            if (ec) return b;
            newest_lib = std::max(newest_lib, time);
        }
        char hex[17];
        std::snprintf(hex, sizeof hex, "%016llx", (unsigned long long)h);
        b.hash = std::string("core:") + hex + ":" + std::to_string(files.size());
        b.fresh = newest_lib >= newest_source;
        return b;
    }();
    return stamp;
}

fs::path cache_dir() {
    const char* dir = std::getenv("MOTEX_TEST_CACHE_DIR");
    return dir && *dir ? fs::path(dir) : binary_dir() / "test-cache";
}

// An entry is its full key, a NUL, then the .mtex bytes: a hash collision reads as a miss.
std::optional<std::vector<uint8_t>> read_entry(const fs::path& file, const std::string& key) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return std::nullopt;
    std::string stored;
    if (!std::getline(in, stored, '\0') || stored != key) return std::nullopt;
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return bytes;
}

void write_entry(const fs::path& file, const std::string& key, const std::vector<uint8_t>& bytes) {
    const fs::path tmp = file.string() + ".tmp-" + std::to_string(::getpid());
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out.write(key.c_str(), std::streamsize(key.size() + 1));
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
        if (!out) return;   // a full disk only costs the next test a build
    }
    std::error_code ec;
    fs::rename(tmp, file, ec);   // atomic: a reader sees the whole entry or none
    if (ec) fs::remove(tmp, ec);
}

// The directory's files, their sizes and times: a shared clip that changes is a new recipe.
std::string directory_stamp(const fs::path& dir) {
    std::string s = dir.string();
    std::error_code ec;
    if (fs::is_regular_file(dir, ec)) return s + ":" + std::to_string(fs::file_size(dir, ec));
    std::vector<std::string> entries;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec))
        if (e.is_regular_file(ec))
            entries.push_back(e.path().string() + ":" + std::to_string(e.file_size(ec)) + ":" +
                              std::to_string(e.last_write_time(ec).time_since_epoch().count()));
    std::sort(entries.begin(), entries.end());
    for (const auto& e : entries) s += ";" + e;
    return s;
}

}   // namespace

std::vector<uint8_t> cached_mtex(const std::string& recipe, const std::function<std::vector<uint8_t>()>& build) {
    const BuilderStamp& stamp = builder_stamp();
    if (stamp.hash.empty()) return build();
    const std::string key = recipe + "\n" + stamp.hash;
    const fs::path dir = cache_dir();
    std::error_code ec;
    fs::create_directories(dir, ec);
    char name[24];
    std::snprintf(name, sizeof name, "%016zx", std::hash<std::string>{}(key));
    const fs::path file = dir / (std::string(name) + ".mtex");
    // Two test processes wanting the same texture: one builds, the other waits and reads it.
    const int lock = ::open((dir / (std::string(name) + ".lock")).c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (lock >= 0) ::flock(lock, LOCK_EX);
    std::vector<uint8_t> bytes;
    if (auto hit = read_entry(file, key)) {
        bytes = std::move(*hit);
    } else {
        bytes = build();
        if (stamp.fresh) write_entry(file, key, bytes);
    }
    if (lock >= 0) ::close(lock);   // releases the flock
    return bytes;
}

std::shared_ptr<const MotionTexture> build_in_memory(const MeshSequence& seq, const BuildParams& params) {
    return MotionTexture::from_bytes(serialize_mtex(build_texture(seq, params)), seq.name + ".mtex");
}

std::vector<uint8_t> demo_mtex_bytes(const std::string& name, int frames, const BuildParams& params) {
    return cached_mtex("demo " + name + " " + std::to_string(frames) + " " + to_json(params).dump(),
                       [&] { return serialize_mtex(build_texture(make_demo(name, frames), params)); });
}

std::shared_ptr<const MotionTexture> demo_texture(const std::string& name, int frames, const BuildParams& params) {
    static std::mutex m;
    static std::map<std::string, std::shared_ptr<const MotionTexture>> cache;
    const std::string key = name + "/" + std::to_string(frames) + "/" + to_json(params).dump();
    std::lock_guard lock(m);
    auto& slot = cache[key];
    if (!slot) slot = MotionTexture::from_bytes(demo_mtex_bytes(name, frames, params), name + ".mtex");
    return slot;
}

std::vector<uint8_t> shared_mtex_bytes(const fs::path& path, const BuildParams& params) {
    return cached_mtex("file " + directory_stamp(path) + " " + to_json(params).dump(), [&] {
        return serialize_mtex(build_texture(load_animation(path.string(), LoadOptions{}), params));
    });
}

std::shared_ptr<const MotionTexture> shared_texture(const std::string& sub, const BuildParams& params) {
    // Absent shared data: the test is reported as skipped (exit 77), never as passed.
    const fs::path path = require_shared_data(sub);
    return MotionTexture::from_bytes(shared_mtex_bytes(path, params), sub + ".mtex");
}

}   // namespace motex::test
