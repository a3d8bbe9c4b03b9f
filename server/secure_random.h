// Random bytes from the kernel's CSPRNG (getrandom(2)): session ids act as capabilities and
// default seeds must not be guessable from earlier ones, so no userspace PRNG is used.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace motex::server {

void secure_random_bytes(void* out, size_t n);   // throws std::system_error if the kernel fails
uint64_t secure_random_u64();
std::string random_hex(size_t bytes);   // 2 * bytes lowercase hex digits

}   // namespace motex::server
