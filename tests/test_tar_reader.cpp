// The upload tar reader (server/tar_reader.h), on archives made here byte by byte: what it
// extracts, and every kind of member it must refuse without leaving files behind.
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "server/tar_reader.h"
#include "test_support.h"

namespace fs = std::filesystem;
using namespace motex::server;

namespace {

// One ustar member (header + data padded to 512).
void add_member(std::vector<uint8_t>& tar, const std::string& name, const std::string& data, char type = '0') {
    uint8_t h[512] = {};
    std::memcpy(h, name.data(), std::min<size_t>(name.size(), 100));
    std::snprintf(reinterpret_cast<char*>(h + 100), 8, "%07o", 0644);
    std::snprintf(reinterpret_cast<char*>(h + 124), 12, "%011llo", (unsigned long long)data.size());
    h[156] = uint8_t(type);
    std::memcpy(h + 257, "ustar", 6);
    std::memcpy(h + 263, "00", 2);
    std::memset(h + 148, ' ', 8);
    unsigned sum = 0;
    for (uint8_t b : h) sum += b;
    std::snprintf(reinterpret_cast<char*>(h + 148), 8, "%06o", sum);
    tar.insert(tar.end(), h, h + 512);
    tar.insert(tar.end(), data.begin(), data.end());
    tar.resize(tar.size() + (512 - data.size() % 512) % 512, 0);
}
void finish(std::vector<uint8_t>& tar) { tar.resize(tar.size() + 1024, 0); }

size_t files_in(const fs::path& d) {
    size_t n = 0;
    for ([[maybe_unused]] auto& e : fs::directory_iterator(d)) ++n;
    return n;
}

const std::string kObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

}   // namespace

TEST_CASE("a tar of .obj frames is extracted flat, other files are skipped", "[tar]") {
    std::vector<uint8_t> tar;
    add_member(tar, "anim/", "", '5');
    add_member(tar, "anim/f0001.obj", kObj);
    add_member(tar, "anim/sub/f0002.OBJ", kObj);
    add_member(tar, "anim/material.mtl", "newmtl x\n");
    finish(tar);
    REQUIRE(is_tar(tar));
    motex::test::TempDir dir("tar_ok");
    auto written = extract_obj_tar(tar, dir.path);
    REQUIRE(written.size() == 2);
    CHECK(fs::exists(dir / "f0001.obj"));
    CHECK(fs::exists(dir / "f0002.OBJ"));
    CHECK(files_in(dir.path) == 2);
    CHECK(motex::test::read_text(dir / "f0001.obj") == kObj);
}

TEST_CASE("hostile members are refused and nothing is kept", "[tar]") {
    struct Case {
        const char* what;
        std::string name;
        char type;
        const char* message;
    };
    const Case cases[] = {
        {"dot-dot", "../evil.obj", '0', "'..'"},
        {"dot-dot inside", "a/../../evil.obj", '0', "'..'"},
        {"absolute", "/tmp/evil.obj", '0', "absolute"},
        {"symlink", "link.obj", '2', "not a regular file"},
        {"hard link", "hard.obj", '1', "not a regular file"},
        {"device", "dev.obj", '3', "not a regular file"},
    };
    for (const Case& c : cases) {
        SECTION(c.what) {
            std::vector<uint8_t> tar;
            add_member(tar, "good.obj", kObj);   // written first, then removed
            add_member(tar, c.name, c.type == '0' ? kObj : "", c.type);
            finish(tar);
            motex::test::TempDir dir("tar_bad");
            try {
                extract_obj_tar(tar, dir.path);
                FAIL("no TarError for " << c.what);
            } catch (const TarError& e) {
                CHECK_THAT(e.what(), Catch::Contains(c.message));
            }
            CHECK(files_in(dir.path) == 0);
            CHECK_FALSE(fs::exists(dir.path.parent_path() / "evil.obj"));
        }
    }
}

TEST_CASE("broken archives: checksum, truncation, duplicates, no frames", "[tar]") {
    motex::test::TempDir dir("tar_broken");
    SECTION("bad checksum") {
        std::vector<uint8_t> tar;
        add_member(tar, "f.obj", kObj);
        finish(tar);
        tar[0] ^= 1;
        CHECK_THROWS_WITH(extract_obj_tar(tar, dir.path), Catch::Contains("checksum"));
    }
    SECTION("a member longer than the archive") {
        std::vector<uint8_t> tar;
        add_member(tar, "f.obj", std::string(2000, 'v'));
        tar.resize(1024);
        CHECK_THROWS_WITH(extract_obj_tar(tar, dir.path), Catch::Contains("truncated"));
    }
    SECTION("two frames with one name") {
        std::vector<uint8_t> tar;
        add_member(tar, "a/f.obj", kObj);
        add_member(tar, "b/f.obj", kObj);
        finish(tar);
        CHECK_THROWS_WITH(extract_obj_tar(tar, dir.path), Catch::Contains("duplicate"));
    }
    SECTION("no .obj at all") {
        std::vector<uint8_t> tar;
        add_member(tar, "readme.txt", "hi");
        finish(tar);
        CHECK_THROWS_WITH(extract_obj_tar(tar, dir.path), Catch::Contains("no .obj"));
    }
    CHECK(files_in(dir.path) == 0);
}

TEST_CASE("is_tar looks for the ustar magic", "[tar]") {
    std::vector<uint8_t> small(100, 0);
    CHECK_FALSE(is_tar(small));
    std::vector<uint8_t> zeros(1024, 0);
    CHECK_FALSE(is_tar(zeros));
    std::vector<uint8_t> tar;
    add_member(tar, "f.obj", kObj);
    CHECK(is_tar(tar));
}
