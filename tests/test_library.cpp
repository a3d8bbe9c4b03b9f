// Library (server/library.h) on a real directory: put/replace/remove, reload picking up new,
// changed, broken and deleted files, and replaced versions marked removed with their id.
#include <catch2/catch.hpp>
#include <fstream>

#include "core/format/error.h"
#include "core/offline/mtex_file.h"
#include "server/library.h"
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
