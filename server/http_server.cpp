#include "server/http_server.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server/socket_stream.h"

namespace motex::server {

void HttpServer::set_idle_timeout(double seconds) {
    idle_timeout_ms_ = int(std::max<long>(1, std::lround(seconds * 1000)));
    set_keep_alive_timeout(std::max<time_t>(1, time_t(std::ceil(seconds))));   // sent in Keep-Alive
}

bool HttpServer::process_and_close_socket(socket_t sock) {
    using std::chrono::microseconds;
    using std::chrono::seconds;
    SocketStream strm(sock, seconds(read_timeout_sec_) + microseconds(read_timeout_usec_),
                      seconds(write_timeout_sec_) + microseconds(write_timeout_usec_));
    // Waits for the next request in slices, so a stopping server closes idle connections within
    // a slice instead of after the whole idle timeout.
    constexpr int kSliceMs = 1000;
    auto next_request = [&] {
        if (strm.has_buffered_input()) return true;
        for (int left = idle_timeout_ms_; left > 0 && svr_sock_ != INVALID_SOCKET; left -= kSliceMs) {
            int r = poll_socket(sock, POLLIN, std::min(left, kSliceMs));
            if (r != 0) return r > 0;
        }
        return false;
    };
    bool ok = false;
    for (size_t left = keep_alive_max_count_; left > 0 && svr_sock_ != INVALID_SOCKET && next_request(); --left) {
        bool connection_closed = false;
        ok = process_request(strm, left == 1, connection_closed, {});
        if (!ok || connection_closed) break;
    }
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return ok;
}

}  // namespace motex::server
