#include "core/runtime/cursor.h"

#include <atomic>
#include <cerrno>

#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/core_names.h>
#include <openssl/params.h>
#include <sys/random.h>

namespace motex {

namespace {

constexpr uint8_t kCursorVersion = 1;
constexpr size_t kBody = 1 + 1 + 2 + 8 + 8 + 8 + 4 + 4 + 2 + 4 + 4 + 2 + 1;   // fields below
constexpr size_t kMac = 16;                                                   // HMAC-SHA256, truncated
constexpr size_t kSize = kBody + kMac;
constexpr char kDefaultKey[] = "motex cursor key: built-in, for local playback only";

std::mutex key_mutex;
std::string key_bytes = kDefaultKey;
std::atomic<uint64_t> key_generation{1};   // bumped by set_cursor_key: per-thread MACs re-key

// One keyed HMAC-SHA256 per thread: OpenSSL's one-shot HMAC() fetches the digest and allocates
// a context on every call, several times the cost of hashing a 48-byte body (a frames body
// signs a cursor every second of it).
class ThreadMac {
public:
    ThreadMac() {
        mac_ = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
        if (mac_) ctx_ = EVP_MAC_CTX_new(mac_);
    }
    ~ThreadMac() {
        EVP_MAC_CTX_free(ctx_);
        EVP_MAC_free(mac_);
    }
    ThreadMac(const ThreadMac&) = delete;
    ThreadMac& operator=(const ThreadMac&) = delete;

    bool sign(const uint8_t* body, size_t n, unsigned char* out, size_t* len) {
        if (!ctx_) return false;
        const uint64_t gen = key_generation.load(std::memory_order_acquire);
        bool ok;
        if (gen != keyed_) {   // first use, or a new key: init with it
            std::string key;
            {
                std::lock_guard lock(key_mutex);
                key = key_bytes;
            }
            char digest[] = "SHA256";
            const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0),
                                         OSSL_PARAM_END};
            ok = EVP_MAC_init(ctx_, reinterpret_cast<const unsigned char*>(key.data()), key.size(), params) == 1;
            OPENSSL_cleanse(key.data(), key.size());
            keyed_ = ok ? gen : 0;
        } else {
            ok = EVP_MAC_init(ctx_, nullptr, 0, nullptr) == 1;   // the same key again
        }
        return ok && EVP_MAC_update(ctx_, body, n) == 1 && EVP_MAC_final(ctx_, out, len, EVP_MAX_MD_SIZE) == 1;
    }

private:
    EVP_MAC* mac_ = nullptr;
    EVP_MAC_CTX* ctx_ = nullptr;
    uint64_t keyed_ = 0;   // the key_generation ctx_ holds
};

void mac(const uint8_t* body, uint8_t out[kMac]) {
    thread_local ThreadMac m;
    unsigned char full[EVP_MAX_MD_SIZE];
    size_t len = 0;
    if (!m.sign(body, kBody, full, &len) || len < kMac) throw CursorError("cursor MAC failed (OpenSSL EVP_MAC)");
    std::memcpy(out, full, kMac);
}
constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

struct Writer {
    uint8_t* p;
    template <class T>
    void put(T v) {
        for (size_t i = 0; i < sizeof(T); ++i) *p++ = uint8_t(uint64_t(v) >> (8 * i));
    }
};
struct Reader {
    const uint8_t* p;
    template <class T>
    T get() {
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

}   // namespace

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
    mac(buf, buf + kBody);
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
    uint8_t expected[kMac];
    mac(buf, expected);
    if (CRYPTO_memcmp(expected, buf + kBody, kMac) != 0)
        throw CursorError("cursor MAC mismatch (corrupted, forged, or made with another key)");
    if (version != kCursorVersion) throw CursorError("cursor version " + std::to_string(version) + " is not supported");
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
    if (kind > uint8_t(kLastTransitionKind)) throw CursorError("cursor names an unknown transition kind");
    c.transition.kind = TransitionKind(kind);
    return c;
}

void set_cursor_key(std::string_view key) {
    if (key.size() < kMinCursorKeyBytes)
        throw std::invalid_argument("cursor key has " + std::to_string(key.size()) + " bytes, needs at least " +
                                    std::to_string(kMinCursorKeyBytes));
    std::lock_guard lock(key_mutex);
    key_bytes = std::string(key);
    key_generation.fetch_add(1, std::memory_order_release);
}

std::string default_cursor_key() { return kDefaultKey; }

std::string random_cursor_key() {
    std::string key(32, '\0');
    size_t got = 0;
    while (got < key.size()) {
        const ssize_t n = ::getrandom(key.data() + got, key.size() - got, 0);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw std::runtime_error(std::string("getrandom failed: ") + std::strerror(errno));
        }
        got += size_t(n);
    }
    return key;
}

std::string read_cursor_key_file(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error("cannot read cursor key file " + path);
    std::string key((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    while (!key.empty() && (key.back() == '\n' || key.back() == '\r' || key.back() == ' ' || key.back() == '\t'))
        key.pop_back();
    if (key.size() < kMinCursorKeyBytes)
        throw std::runtime_error("cursor key file " + path + " holds " + std::to_string(key.size()) +
                                 " bytes, needs at least " + std::to_string(kMinCursorKeyBytes) +
                                 " (e.g. openssl rand -hex 32 > " + path + ")");
    return key;
}

}   // namespace motex
