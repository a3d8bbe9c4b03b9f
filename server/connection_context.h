// Per-connection state shared by the connection loop (server/http_server.cpp), its stream
// (server/socket_stream.h) and the handlers that answer on the connection's thread: what used to
// be five separate thread-locals (request id, request start, stream bytes, the request head's
// facts, the writer-gate slot held).
//
// The loop owns one ConnectionContext per connection and hands it to its SocketStream, which
// passes the held gate to WriterGate explicitly. httplib calls handlers with only the Request
// and Response, so they reach the context through current(): one thread-local pointer, set by a
// ConnectionScope for as long as the loop serves the connection.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "server/request_head.h"

namespace motex::server {

class WriterGate;
class SocketStream;
struct StreamPlan;
struct DetachedBody;

struct ConnectionContext {
    RequestContext request;                                // this request's head facts
    std::string request_id;                                // X-Request-Id of the request being answered
    std::chrono::steady_clock::time_point request_start;   // for the request log
    uint64_t stream_bytes = 0;                             // stream body bytes of this request (request log)
    WriterGate* held_gate = nullptr;                       // the gate whose slot this connection's writer holds
    const std::atomic<size_t>* pool_backlog = nullptr;     // connections waiting for a worker (null: not known)
    size_t route = 0;   // the route answering (Metrics RouteId, for its duration histogram); 0: none matched

    // Live streams handed to a pacer (server/pacer.h): the loop sets can_detach when it has
    // pacers; a live stream's body, once its HELLO is out, sets `detached` and stops, and the
    // loop passes the socket, this context and the plan to a pacer instead of closing it.
    bool can_detach = false;
    std::shared_ptr<const StreamPlan> detached;
    // The same for a frames body (server/pacer_body.h): set by its provider after the response
    // head; a pacer writes the body and hands a keep-alive connection back.
    std::shared_ptr<DetachedBody> detached_body;
    // The connection's stream (null outside the connection loop): a body is only detached when
    // no next request is buffered behind this one, since the pacer would not see it.
    const SocketStream* stream = nullptr;
    // A whole frames body its worker wrote at once (start_whole_body): httplib was stopped after
    // the head, but the response is complete and the connection goes on.
    bool body_written = false;
    // TCP_NOTSENT_LOWAT for the socket once a frames body goes on it (0: the kernel's default).
    size_t body_lowat = 0;
    int lowat_set = -1;   // the TCP_NOTSENT_LOWAT this loop last set on the socket (-1: not known)
    // Set by the request logger for a detached stream: the log line and duration metric of the
    // request, written by the pacer when the stream ends (with its bytes and its whole life).
    std::function<void(ConnectionContext&)> log_end;

    // The context of the connection this thread serves; outside a ConnectionScope (unit tests,
    // threads of ours) a per-thread one.
    static ConnectionContext& current();
    // A detached response's end (a pacer's stream or body): its request log line and duration
    // metric, written with this context current.
    void log_detached_end();
};

class ConnectionScope {
public:
    explicit ConnectionScope(ConnectionContext& c);
    ~ConnectionScope();
    ConnectionScope(const ConnectionScope&) = delete;
    ConnectionScope& operator=(const ConnectionScope&) = delete;

private:
    ConnectionContext* previous_;
};

}   // namespace motex::server
