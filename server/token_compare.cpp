#include "server/token_compare.h"

#include <xxhash.h>

#include "server/secure_random.h"

namespace motex::server {

bool token_equal(std::string_view presented, std::string_view expected) {
    static const uint64_t key = secure_random_u64();
    const XXH128_hash_t a = XXH3_128bits_withSeed(presented.data(), presented.size(), key);
    const XXH128_hash_t b = XXH3_128bits_withSeed(expected.data(), expected.size(), key);
    volatile uint64_t diff = (a.low64 ^ b.low64) | (a.high64 ^ b.high64);
    return diff == 0;
}

}   // namespace motex::server
