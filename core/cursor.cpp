#include "core/cursor.h"

#include <cstring>
#include <xxhash.h>

namespace motex {

namespace {

constexpr uint8_t kCursorVersion = 1;
constexpr size_t kBody = 1 + 1 + 2 + 8 + 8 + 8 + 4 + 4 + 2 + 4 + 4 + 2 + 1;   // fields below
constexpr size_t kSize = kBody + 4;                                              // + checksum
constexpr uint32_t kChecksumSeed = 0x6d6f7478;   // "motx"
constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

struct Writer {
    uint8_t* p;
    template <class T> void put(T v) {
        for (size_t i = 0; i < sizeof(T); ++i) *p++ = uint8_t(uint64_t(v) >> (8 * i));
    }
};
struct Reader {
    const uint8_t* p;
    template <class T> T get() {
        uint64_t v = 0;
        for (size_t i = 0; i < sizeof(T); ++i) v |= uint64_t(*p++) << (8 * i);
        return T(v);
    }
};

int decode_char(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '-') return 62;
    if (c == '_') return 63;
    return -1;
}

}  // namespace

std::string encode_cursor(const Cursor& c) {
    uint8_t buf[kSize];
    Writer w{buf};
    w.put<uint8_t>(kCursorVersion);
    w.put<uint8_t>(c.flags);
    w.put<uint16_t>(c.step);
    w.put<uint64_t>(c.texture);
    w.put<uint64_t>(c.seed);
    w.put<uint64_t>(c.index);
    w.put<uint32_t>(c.frame);
    w.put<uint32_t>(c.pending);
    w.put<uint16_t>(c.run);
    w.put<uint32_t>(c.transition.from);
    w.put<uint32_t>(c.transition.landing);
    w.put<uint16_t>(c.transition.steps);
    w.put<uint8_t>(uint8_t(c.transition.kind));
    w.put<uint32_t>(XXH32(buf, kBody, kChecksumSeed));
    std::string out;
    out.reserve((kSize * 4 + 2) / 3);
    for (size_t i = 0; i < kSize; i += 3) {
        uint32_t v = uint32_t(buf[i]) << 16;
        if (i + 1 < kSize) v |= uint32_t(buf[i + 1]) << 8;
        if (i + 2 < kSize) v |= buf[i + 2];
        out += kAlphabet[(v >> 18) & 63];
        out += kAlphabet[(v >> 12) & 63];
        if (i + 1 < kSize) out += kAlphabet[(v >> 6) & 63];
        if (i + 2 < kSize) out += kAlphabet[v & 63];
    }
    return out;
}

Cursor decode_cursor(std::string_view text) {
    const size_t expected_chars = (kSize * 8 + 5) / 6;
    if (text.size() != expected_chars)
        throw CursorError("cursor has " + std::to_string(text.size()) + " characters, expected " +
                          std::to_string(expected_chars) + " (truncated or not a cursor)");
    uint8_t buf[kSize + 3] = {};
    size_t bits = 0, n = 0;
    uint32_t acc = 0;
    for (char ch : text) {
        int d = decode_char(ch);
        if (d < 0) throw CursorError("cursor contains a character outside base64url");
        acc = (acc << 6) | uint32_t(d);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            buf[n++] = uint8_t(acc >> bits);
        }
    }
    if (n != kSize || (acc & ((1u << bits) - 1)) != 0) throw CursorError("cursor is not canonical base64url");
    Reader r{buf};
    Cursor c;
    uint8_t version = r.get<uint8_t>();
    if (XXH32(buf, kBody, kChecksumSeed) != Reader{buf + kBody}.get<uint32_t>())
        throw CursorError("cursor checksum mismatch (corrupted or forged)");
    if (version != kCursorVersion)
        throw CursorError("cursor version " + std::to_string(version) + " is not supported");
    c.flags = r.get<uint8_t>();
    c.step = r.get<uint16_t>();
    c.texture = r.get<uint64_t>();
    c.seed = r.get<uint64_t>();
    c.index = r.get<uint64_t>();
    c.frame = r.get<uint32_t>();
    c.pending = r.get<uint32_t>();
    c.run = r.get<uint16_t>();
    c.transition.from = r.get<uint32_t>();
    c.transition.landing = r.get<uint32_t>();
    c.transition.steps = r.get<uint16_t>();
    uint8_t kind = r.get<uint8_t>();
    if (kind > uint8_t(TransitionKind::Blend)) throw CursorError("cursor names an unknown transition kind");
    c.transition.kind = TransitionKind(kind);
    return c;
}

}  // namespace motex
