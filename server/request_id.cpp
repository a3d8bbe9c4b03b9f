#include "server/request_id.h"

#include <atomic>

#include "server/connection_context.h"
#include "server/secure_random.h"

namespace motex::server {

std::string new_request_id() {
    static const std::string process_tag = random_hex(3);
    static std::atomic<uint64_t> counter{0};
    return process_tag + "-" + std::to_string(++counter);
}

std::string& current_request_id() { return ConnectionContext::current().request_id; }

}   // namespace motex::server
