// Library (server/library.h) on a real directory: put/replace/remove, reload picking up new,
// changed, broken and deleted files, and replaced versions marked removed with their id; the
// watcher (inotify and polling) following what another process writes.
#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <thread>

#include "core/format/error.h"
#include "core/offline/mtex_file.h"
#include "server/library.h"
#include "server/library_watch.h"
#include "test_support.h"

namespace fs = std::filesystem;
using namespace motex;
using namespace motex::server;

namespace {
// Built once per recipe (test::cached_mtex): the library only stores and loads the bytes.
std::vector<uint8_t> mtex_bytes(const std::string& demo, int frames) { return test::demo_mtex_bytes(demo, frames); }
void write_file(const fs::path& p, const std::vector<uint8_t>& b) {
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
}   // namespace

TEST_CASE("put adds, replaces and writes DIR/<id>.mtex, remove ends every version", "[library]") {
    test::TempDir dir("library_put");
    std::vector<std::string> log;
    Library lib(dir.path, [&](const std::string& l) { log.push_back(l); });
    CHECK(lib.size() == 0);
    bool replaced = true;
    auto v1 = lib.put("flag", mtex_bytes("flag", 40), &replaced);
    CHECK_FALSE(replaced);
    CHECK(fs::exists(lib.path_of("flag")));
    CHECK(lib.get("flag") == v1);
    auto v2 = lib.put("flag", mtex_bytes("flag", 48), &replaced);
    CHECK(replaced);
    CHECK(v2->texture->version() != v1->texture->version());
    CHECK(lib.get("flag") == v2);
    CHECK_FALSE(v1->removed);   // replaced, not removed: its streams play on
    REQUIRE(lib.remove("flag"));
    CHECK(v1->removed);
    CHECK(v2->removed);
    CHECK_FALSE(fs::exists(lib.path_of("flag")));
    CHECK(lib.get("flag") == nullptr);
    CHECK_FALSE(lib.remove("flag"));
}

TEST_CASE("put rejects bytes that are not a .mtex before touching disk", "[library]") {
    test::TempDir dir("library_bad");
    Library lib(dir.path, [](const std::string&) {});
    std::vector<uint8_t> junk = {'M', 'O', 'T', 'E', 'X', 'T', 'E', 'X', 1, 2, 3};
    CHECK_THROWS_AS(lib.put("junk", junk), InputError);
    CHECK_FALSE(fs::exists(lib.path_of("junk")));
    CHECK(lib.size() == 0);
}

TEST_CASE("reload loads new files, keeps unchanged ones, drops deleted ones, skips broken ones", "[library]") {
    test::TempDir dir("library_reload");
    Library lib(dir.path, [](const std::string&) {});
    write_file(dir / "a.mtex", mtex_bytes("flag", 40));
    write_file(dir / "b.mtex", mtex_bytes("flag", 44));
    auto r = lib.reload();
    CHECK(r.loaded == 2);
    CHECK(lib.size() == 2);
    auto list = lib.list();
    REQUIRE(list.size() == 2);
    CHECK(list[0]->id == "a");   // sorted by id
    CHECK(list[1]->id == "b");

    r = lib.reload();
    CHECK(r.unchanged == 2);
    CHECK(r.loaded == 0);

    auto b = lib.get("b");
    fs::remove(dir / "b.mtex");
    {
        std::ofstream f(dir / "c.mtex", std::ios::binary);
        f << "not a texture";
    }
    r = lib.reload();
    CHECK(r.removed == 1);
    CHECK(r.failed == 1);
    CHECK(b->removed);
    CHECK(lib.get("c") == nullptr);
    CHECK(lib.size() == 1);
}

TEST_CASE("reload sees a replace that keeps the file's mtime (a new inode)", "[library]") {
    test::TempDir dir("library_stamp");
    Library lib(dir.path, [](const std::string&) {});
    write_file_atomic((dir / "a.mtex").string(), mtex_bytes("flag", 40));
    REQUIRE(lib.reload().loaded == 1);
    const auto v1 = lib.get("a")->texture->version();
    const auto mtime = fs::last_write_time(dir / "a.mtex");
    // As `cp -p` or rsync would: new content under the old timestamp.
    write_file_atomic((dir / "a.mtex").string(), mtex_bytes("flag", 44));
    fs::last_write_time(dir / "a.mtex", mtime);
    auto r = lib.reload();
    CHECK(r.loaded == 1);
    CHECK(lib.get("a")->texture->version() != v1);
    CHECK(lib.reloads(ReloadTrigger::Api) == 2);
}

namespace {
// Polls `done` for up to 10 s (a timeout, not a timing check: the 2 s bound is checked over
// real replicas in test_server_cluster); returns the seconds it took, or -1.
template <class F>
double within(F done) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto limit = std::chrono::duration<double>(10.0);
    while (std::chrono::steady_clock::now() - t0 < limit) {
        if (done()) return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return done() ? limit.count() : -1;
}
}   // namespace

TEST_CASE("the watcher loads, replaces and removes what another process writes, and ignores temp files",
          "[library][watch]") {
    test::TempDir dir("library_watch");
    Library lib(dir.path, [](const std::string&) {});
    lib.reload(ReloadTrigger::Start);
    const auto bytes40 = mtex_bytes("flag", 40), bytes44 = mtex_bytes("flag", 44);
    const bool poll = GENERATE(false, true);
    INFO((poll ? "polling every 0.1 s, no inotify" : "inotify"));
    LibraryWatch watch(lib, WatchOptions{!poll, poll ? 0.1 : 0}, [](const std::string&) {});
    CHECK(watch.inotify_active() == !poll);
    const auto trigger = poll ? ReloadTrigger::Poll : ReloadTrigger::Watch;

    write_file_atomic((dir / "a.mtex").string(), bytes40);
    double t = within([&] { return lib.get("a") != nullptr; });
    INFO("loaded after " << t << " s");
    REQUIRE(t >= 0);
    auto v1 = lib.get("a");

    write_file_atomic((dir / "a.mtex").string(), bytes44);
    t = within([&] { return lib.get("a") != v1; });
    INFO("replaced after " << t << " s");
    REQUIRE(t >= 0);
    CHECK_FALSE(v1->removed);   // a replaced version plays on
    auto v2 = lib.get("a");

    // The temp files of atomic writes, dot files and .jobs/ start no reload.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const uint64_t before = lib.reloads(trigger);
    write_file((dir / "b.mtex.tmp-1234"), bytes40);
    write_file((dir / ".hidden.mtex"), bytes40);
    fs::create_directories(dir / ".jobs");
    write_file((dir / ".jobs" / "j-1.json"), {'{', '}'});
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    CHECK(lib.reloads(trigger) == before);
    CHECK(lib.size() == 1);

    fs::remove(dir / "a.mtex");
    t = within([&] { return lib.get("a") == nullptr; });
    INFO("removed after " << t << " s");
    REQUIRE(t >= 0);
    CHECK(v1->removed);   // every version's streams end with texture_removed
    CHECK(v2->removed);
    watch.stop();
    watch.stop();   // idempotent; the destructor stops again
}

TEST_CASE("a file rewritten in place under the same size and mtime differs by its header while recent", "[library]") {
    test::TempDir dir("library_head");
    const fs::path p = dir / "a.mtex";
    auto write_in_place = [&](char fill) {
        std::fstream f(p, std::ios::binary | std::ios::in | std::ios::out);
        std::string s(100, fill);
        f.write(s.data(), std::streamsize(s.size()));
    };
    { std::ofstream(p, std::ios::binary) << std::string(100, 'a'); }
    const auto mtime = fs::last_write_time(p);
    auto s1 = stamp_of(p);
    REQUIRE(s1);
    CHECK(s1->has_head);
    write_in_place('b');   // same inode, same size
    fs::last_write_time(p, mtime);
    auto s2 = stamp_of(p);
    REQUIRE(s2);
    CHECK(s1->inode == s2->inode);
    CHECK(s1->mtime_ns == s2->mtime_ns);
    CHECK_FALSE(same_file(*s1, *s2));
    // An old file is trusted by its stat alone (no read per scan).
    fs::last_write_time(p, fs::file_time_type::clock::now() - std::chrono::hours(1));
    auto s3 = stamp_of(p);
    REQUIRE(s3);
    CHECK_FALSE(s3->has_head);
    CHECK(same_file(*s3, *stamp_of(p)));
    CHECK_FALSE(stamp_of(dir / "missing.mtex"));
    CHECK_FALSE(stamp_of(dir.path));   // not a regular file
}
