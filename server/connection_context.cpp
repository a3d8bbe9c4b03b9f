#include "server/connection_context.h"

namespace motex::server {

namespace {
thread_local ConnectionContext* current_context = nullptr;
}

ConnectionContext& ConnectionContext::current() {
    if (current_context) return *current_context;
    static thread_local ConnectionContext own;
    return own;
}

ConnectionScope::ConnectionScope(ConnectionContext& c) : previous_(current_context) { current_context = &c; }
ConnectionScope::~ConnectionScope() { current_context = previous_; }

void ConnectionContext::log_detached_end() {
    if (!log_end) return;
    ConnectionScope scope(*this);
    log_end(*this);
}

// The accessors the rest of motexd uses (request_head.h, request_id.h, streaming.h).
RequestContext& request_context() { return ConnectionContext::current().request; }

}   // namespace motex::server
