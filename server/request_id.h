// Request ids ("<process tag>-<counter>", sent as X-Request-Id and in every JSON error) and the
// id of the request the current thread is answering.
#pragma once
#include <string>

namespace motex::server {

std::string new_request_id();
std::string& current_request_id();   // of this connection (ConnectionContext); set by the pre-routing handler

}   // namespace motex::server
