// Content hashing (XXH3-128): the identity of a .mtex image and of anything else we version
// by content. Not cryptographic: it detects corruption and changes, not tampering.
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <string>

namespace motex {

struct ContentHash {
    // Canonical (big-endian) XXH128 bytes: hex() matches `xxh128sum` of the same bytes.
    std::array<uint8_t, 16> bytes{};

    std::string hex() const;   // 32 lowercase hex chars
    uint64_t id() const;       // first 8 bytes read as a little-endian u64
    bool operator==(const ContentHash&) const = default;
};

ContentHash content_hash(std::span<const uint8_t> data);

// Incremental form, for data that is not contiguous.
class ContentHasher {
public:
    ContentHasher();
    ~ContentHasher();
    ContentHasher(const ContentHasher&) = delete;
    ContentHasher& operator=(const ContentHasher&) = delete;
    void update(std::span<const uint8_t> data);
    ContentHash finish() const;

private:
    void* state_;   // XXH3_state_t, kept opaque so <xxhash.h> stays out of this header
};

}   // namespace motex
