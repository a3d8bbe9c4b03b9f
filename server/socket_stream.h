// httplib::Stream over one accepted TCP socket, owned by motexd's connection loop
// (server/http_server.h) instead of httplib's internal SocketStream.
//
// Reads go through a small buffer (httplib parses request lines a byte at a time), so a request
// that arrived with the previous one is seen by has_buffered_input(). Writes are non-blocking
// sends that wait in poll() only when the socket buffer is full, and fail after the write
// timeout, so a stalled reader is dropped as with httplib's own stream.
#pragma once
#include <array>
#include <chrono>
#include <httplib.h>

namespace motex::server {

class SocketStream final : public httplib::Stream {
public:
    SocketStream(int sock, std::chrono::microseconds read_timeout, std::chrono::microseconds write_timeout);

    bool is_readable() const override;
    bool is_writable() const override;
    ssize_t read(char* ptr, size_t size) override;
    ssize_t write(const char* ptr, size_t size) override;
    void get_remote_ip_and_port(std::string& ip, int& port) const override;
    void get_local_ip_and_port(std::string& ip, int& port) const override;
    socket_t socket() const override { return sock_; }

    bool has_buffered_input() const { return off_ < len_; }

private:
    int sock_;
    int read_timeout_ms_;
    int write_timeout_ms_;
    std::array<char, 4096> buf_;
    size_t off_ = 0;
    size_t len_ = 0;
};

// poll() for `events` on `sock` for up to `timeout_ms`, retrying on EINTR: > 0 ready, 0 timed out.
int poll_socket(int sock, short events, int timeout_ms);

}  // namespace motex::server
