#include "server/secure_random.h"

#include <cerrno>
#include <sys/random.h>
#include <system_error>

namespace motex::server {

void secure_random_bytes(void* out, size_t n) {
    auto* p = static_cast<unsigned char*>(out);
    while (n > 0) {
        ssize_t r = ::getrandom(p, n, 0);
        if (r < 0) {
            if (errno == EINTR) continue;
            throw std::system_error(errno, std::generic_category(), "getrandom");
        }
        p += r;
        n -= size_t(r);
    }
}

uint64_t secure_random_u64() {
    uint64_t v;
    secure_random_bytes(&v, sizeof v);
    return v;
}

std::string random_hex(size_t bytes) {
    static const char* hex = "0123456789abcdef";
    std::string raw(bytes, '\0'), out;
    secure_random_bytes(raw.data(), bytes);
    out.reserve(2 * bytes);
    for (unsigned char b : raw) {
        out += hex[b >> 4];
        out += hex[b & 15];
    }
    return out;
}

}   // namespace motex::server
