#include <catch2/catch.hpp>

#include "core/cursor.h"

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
    CHECK(text.size() < 80);
    CHECK(text.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_") == std::string::npos);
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
