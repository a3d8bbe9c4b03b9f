// Whether this test binary is built with AddressSanitizer or ThreadSanitizer: a sanitized
// process is 3-15x slower, so the tests that read a stream at a fixed rate, or bound a wall
// time, scale to it (the Release run keeps the full rates).
#pragma once

namespace motex::test {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
#else
inline constexpr bool kSanitized = false;
#endif

}   // namespace motex::test
