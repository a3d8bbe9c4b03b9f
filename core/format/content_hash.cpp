#include "core/format/content_hash.h"

#include <cstring>
#include <new>
#include <xxhash.h>

namespace motex {

namespace {
ContentHash from_xxh(XXH128_hash_t h) {
    XXH128_canonical_t c;
    XXH128_canonicalFromHash(&c, h);
    ContentHash out;
    static_assert(sizeof(c.digest) == 16);
    std::memcpy(out.bytes.data(), c.digest, 16);
    return out;
}
}   // namespace

std::string ContentHash::hex() const {
    static const char digits[] = "0123456789abcdef";
    std::string s(32, '0');
    for (size_t i = 0; i < 16; ++i) {
        s[2 * i] = digits[bytes[i] >> 4];
        s[2 * i + 1] = digits[bytes[i] & 15];
    }
    return s;
}

uint64_t ContentHash::id() const {
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | bytes[size_t(i)];
    return v;
}

ContentHash content_hash(std::span<const uint8_t> data) { return from_xxh(XXH3_128bits(data.data(), data.size())); }

ContentHasher::ContentHasher() : state_(XXH3_createState()) {
    if (!state_) throw std::bad_alloc();
    XXH3_128bits_reset(static_cast<XXH3_state_t*>(state_));
}

ContentHasher::~ContentHasher() { XXH3_freeState(static_cast<XXH3_state_t*>(state_)); }

void ContentHasher::update(std::span<const uint8_t> data) {
    XXH3_128bits_update(static_cast<XXH3_state_t*>(state_), data.data(), data.size());
}

ContentHash ContentHasher::finish() const {
    return from_xxh(XXH3_128bits_digest(static_cast<const XXH3_state_t*>(state_)));
}

}   // namespace motex
