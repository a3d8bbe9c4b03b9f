// Bearer-token comparison that leaks neither content nor length through timing: both strings
// are hashed with a per-process random key (XXH3-128; the hash of the presented token depends
// only on what the client sent), and the two digests are compared in constant time.
#pragma once
#include <string_view>

namespace motex::server {

bool token_equal(std::string_view presented, std::string_view expected);

}   // namespace motex::server
