// motexd's httplib::Server: exposes the listening socket (to raise the backlog) and runs each
// connection's keep-alive loop itself.
//
// cpp-httplib 0.11.4 waits for a keep-alive connection's next request in a loop of poll(10 ms) +
// sleep(1 ms) on the connection's thread (httplib::detail::keep_alive): ~90 wake-ups a second per
// idle connection. With 1,000 keep-alive connections, each idle while its last response drains
// from the socket buffer, that is ~90,000 useless wake-ups a second that starved the client and
// the writers (frames responses at 0.1x nginx). Here a connection's thread sleeps in one poll()
// until its next request arrives (httplib's process_request, which is protected, then parses and
// answers it exactly as before), and writes go through server/socket_stream.h.
#pragma once
#include <httplib.h>

namespace motex::server {

class HttpServer : public httplib::Server {
public:
    int listen_socket() const { return svr_sock_; }
    // Idle keep-alive connections are closed after this long.
    void set_idle_timeout(double seconds);

private:
    bool process_and_close_socket(socket_t sock) override;

    int idle_timeout_ms_ = 5000;
};

}  // namespace motex::server
