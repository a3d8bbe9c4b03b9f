#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <thread>

#include "core/runtime/cursor.h"
#include "tests/test_support.h"

using namespace motex;

static Cursor sample() {
    Cursor c;
    c.texture = 0x0123456789abcdefull;
    c.seed = 18446744073709551615ull;
    c.index = 123456789;
    c.frame = 17;
    c.step = 3;
    c.flags = kCursorOnDemand;
    c.run = 5;
    c.pending = 9;
    c.transition.from = 40;
    c.transition.landing = 2;
    c.transition.steps = 7;
    c.transition.kind = TransitionKind::Spline;
    return c;
}

TEST_CASE("cursor round-trips every field") {
    Cursor c = sample();
    std::string text = encode_cursor(c);
    CHECK(text.size() == 87);   // 49 bytes of state + a 16-byte MAC
    CHECK(text.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_") ==
          std::string::npos);
    CHECK(decode_cursor(text) == c);
    Cursor d;
    CHECK(decode_cursor(encode_cursor(d)) == d);
}

TEST_CASE("cursor rejects truncation, padding, garbage and every single-character change") {
    const std::string text = encode_cursor(sample());
    CHECK_THROWS_AS(decode_cursor(""), CursorError);
    CHECK_THROWS_AS(decode_cursor(text.substr(0, text.size() - 1)), CursorError);
    CHECK_THROWS_AS(decode_cursor(text + "A"), CursorError);
    CHECK_THROWS_AS(decode_cursor(std::string(text.size(), '!')), CursorError);
    std::string nul = text;
    nul[5] = '\0';
    CHECK_THROWS_AS(decode_cursor(nul), CursorError);
    const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
    for (size_t i = 0; i < text.size(); ++i) {
        std::string forged = text;
        forged[i] = alphabet[(alphabet.find(text[i]) + 1) % 64];
        INFO("position " << i);
        CHECK_THROWS_AS(decode_cursor(forged), CursorError);
    }
}

namespace {
// Restores the built-in key when a test that changes it ends.
struct KeyGuard {
    ~KeyGuard() { set_cursor_key(default_cursor_key()); }
};
}   // namespace

TEST_CASE("cursor: a cursor made with another key is rejected, one made with the same key resumes") {
    KeyGuard guard;
    const Cursor c = sample();
    set_cursor_key("replica key A, shared by every replica");
    const std::string a = encode_cursor(c);
    CHECK(decode_cursor(a) == c);
    set_cursor_key(random_cursor_key());
    CHECK_THROWS_AS(decode_cursor(a), CursorError);
    set_cursor_key("replica key A, shared by every replica");
    CHECK(decode_cursor(a) == c);
    set_cursor_key(default_cursor_key());
    CHECK_THROWS_AS(decode_cursor(a), CursorError);   // the public built-in key cannot forge it
}

// Known answers, made by OpenSSL's one-shot HMAC() before the MAC kept a keyed context per
// thread: the same key must give the same cursor, on any thread, and a new key must take effect
// on threads that already signed with the old one.
TEST_CASE("cursor: the MAC is HMAC-SHA256 of the fields, on every thread, and follows a new key") {
    KeyGuard guard;
    Cursor c;
    c.texture = 0x0123456789abcdefull;
    c.seed = 42;
    c.index = 1000;
    c.frame = 7;
    c.run = 3;
    const std::string with_default =
        "AQAAAO_Nq4lnRSMBKgAAAAAAAADoAwAAAAAAAAcAAAD_____AwAAAAAAAAAAAAEAAI0x4zXuBvpzsUdawyi2FNo";
    const std::string with_key =
        "AQAAAO_Nq4lnRSMBKgAAAAAAAADoAwAAAAAAAAcAAAD_____AwAAAAAAAAAAAAEAAD-gEL0E2UQXA5ywOYC0x6w";
    set_cursor_key(default_cursor_key());
    CHECK(encode_cursor(c) == with_default);
    std::string other;
    std::thread([&] { other = encode_cursor(c); }).join();
    CHECK(other == with_default);
    set_cursor_key("a key of at least sixteen bytes");
    CHECK(encode_cursor(c) == with_key);   // this thread signed with the old key just before
    std::thread([&] { other = encode_cursor(c); }).join();
    CHECK(other == with_key);
    CHECK(decode_cursor(with_key) == c);
    CHECK_THROWS_AS(decode_cursor(with_default), CursorError);
}

TEST_CASE("cursor: forging with the old public checksum no longer works") {
    // The XXH32-checksummed format of earlier builds: a well-formed 71-character cursor.
    CHECK_THROWS_AS(decode_cursor(std::string(71, 'A')), CursorError);
    // Flipping a field and recomputing anything public cannot pass: every bit of the body is MACed.
    const std::string text = encode_cursor(sample());
    CHECK_THROWS_AS(decode_cursor(text.substr(0, 40) + (text[40] == 'A' ? 'B' : 'A') + text.substr(41)), CursorError);
}

TEST_CASE("cursor: keys are at least 16 bytes, key files are trimmed and checked") {
    KeyGuard guard;
    CHECK_THROWS_AS(set_cursor_key("short"), std::invalid_argument);
    CHECK(random_cursor_key().size() == 32);
    CHECK(random_cursor_key() != random_cursor_key());
    test::TempDir dir("cursor-key");
    const auto path = (dir / "key").string();
    std::ofstream(path) << "0123456789abcdef0123456789abcdef\n";
    CHECK(read_cursor_key_file(path) == "0123456789abcdef0123456789abcdef");
    std::ofstream(path, std::ios::trunc) << "too short\n";
    CHECK_THROWS_AS(read_cursor_key_file(path), std::runtime_error);
    CHECK_THROWS_AS(read_cursor_key_file((dir / "missing").string()), std::runtime_error);
}
