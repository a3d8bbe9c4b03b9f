// Open client connections, wherever their socket is (on a worker, in the idle parker, on a
// pacer): counted when accepted, uncounted when closed for good, so --max-connections can refuse
// new ones (server/http_server.cpp) and /metrics shows them (motexd_open_connections).
//
// A connection's socket moves between owners as a bare fd; whichever owner closes it for good
// calls close_connection(), never ::close().
#pragma once
#include <atomic>
#include <cstdint>
#include <unistd.h>

namespace motex::server {

inline std::atomic<int64_t>& open_connections() {
    static std::atomic<int64_t> n{0};
    return n;
}

// Connections refused by --max-connections (motexd_connections_refused_total).
inline std::atomic<uint64_t>& refused_connections() {
    static std::atomic<uint64_t> n{0};
    return n;
}

inline void close_connection(int fd) {
    ::close(fd);
    open_connections().fetch_sub(1, std::memory_order_relaxed);
}

}   // namespace motex::server
