// httplib::Stream over one accepted TCP socket, owned by motexd's connection loop
// (server/http_server.h) instead of httplib's internal SocketStream.
//
// A reader that takes nothing for a second while other connections wait for a worker is dropped
// (the pool is small, server/http_server.h): a few clients that stop reading long bodies must not
// hold every worker for the whole write timeout.
//
// Reads go through a small buffer (httplib parses request lines a byte at a time), so a request
// that arrived with the previous one is seen by has_buffered_input(). Writes are non-blocking
// sends that wait in poll() only when the socket buffer is full, and fail after the write
// timeout, so a stalled reader is dropped as with httplib's own stream.
#pragma once
#include <array>
#include <chrono>
#include <httplib.h>
#include <string>
#include <poll.h>

#include "server/request_head.h"

namespace motex::server {

struct ConnectionContext;

class SocketStream final : public httplib::Stream {
public:
    // `conn`: the connection's context (its held writer-gate slot); null: the current one.
    SocketStream(int sock, std::chrono::microseconds read_timeout, std::chrono::microseconds write_timeout,
                 ConnectionContext* conn = nullptr);

    bool is_readable() const override;
    bool is_writable() const override;
    ssize_t read(char* ptr, size_t size) override;
    ssize_t write(const char* ptr, size_t size) override;
    void get_remote_ip_and_port(std::string& ip, int& port) const override;
    void get_local_ip_and_port(std::string& ip, int& port) const override;
    socket_t socket() const override { return sock_; }

    bool has_buffered_input() const { return !pending_.empty() || off_ < len_; }
    // The caller's own poll (or the idle parker's epoll) saw the socket readable: the next read
    // skips its poll() (a ready poll is a syscall per wait, four a request before this).
    void mark_readable() { readable_ = true; }
    bool ready_to_read() const { return readable_ || has_buffered_input(); }

    // Reads until the end of a request head (server/request_head.h) into `head`, leaving what
    // follows buffered. False if the peer closed, `max_bytes` passed, or `give_up()` said so
    // (checked between waits of at most 250 ms); `too_large` tells the second case.
    template <class GiveUp>
    bool read_head(std::string& head, size_t max_bytes, bool& too_large, GiveUp give_up);
    // Serves `head` before anything buffered (the checked, rewritten head for httplib), then at
    // most `body_cap` more bytes for this request: a read past it fails and sets `over`.
    void push_head(std::string head, uint64_t body_cap, bool* over);

private:
    ssize_t read_raw(char* ptr, size_t size);
    // Waits until the socket takes bytes: > 0 ready, 0 stalled (past the write timeout, or past
    // kBackloggedStallMs while connections wait for a worker), < 0 error.
    int wait_writable();
    std::string pending_;   // served first (a rewritten head)
    size_t pending_off_ = 0;
    size_t head_left_ = 0;   // bytes of pending_ that are head, not body
    uint64_t body_left_ = UINT64_MAX;
    bool* over_ = nullptr;

    ConnectionContext* conn_;
    int sock_;
    int read_timeout_ms_;
    int write_timeout_ms_;
    std::array<char, 4096> buf_;
    size_t off_ = 0;
    size_t len_ = 0;
    bool readable_ = false;   // mark_readable() since the last recv
    struct Address {
        std::string ip;
        int port = -1;   // -1: not asked yet
    };
    void address(bool peer, Address& known, std::string& ip, int& port) const;
    mutable Address remote_, local_;   // asked once per loop
};

// poll() for `events` on `sock` for up to `timeout_ms`, retrying on EINTR: > 0 ready, 0 timed out.
int poll_socket(int sock, short events, int timeout_ms);

template <class GiveUp>
bool SocketStream::read_head(std::string& head, size_t max_bytes, bool& too_large, GiveUp give_up) {
    head.clear();
    too_large = false;
    for (;;) {
        // Whatever is buffered first, then the socket (never reading past what is needed twice).
        if (!ready_to_read()) {
            for (;;) {
                if (give_up()) return false;
                int r = poll_socket(sock_, POLLIN, 250);
                if (r < 0) return false;
                if (r > 0) break;
            }
        }
        char chunk[4096];
        ssize_t n = read_raw(chunk, sizeof chunk);
        if (n <= 0) return false;
        const size_t scan_from = head.size() > 3 ? head.size() - 3 : 0;
        head.append(chunk, size_t(n));
        size_t end = find_head_end(std::string_view(head).substr(scan_from));
        if (end != std::string_view::npos) {
            end += scan_from;
            // Bytes past the head go back in front of the buffer.
            std::string rest = head.substr(end);
            rest.append(pending_, pending_off_, std::string::npos);
            pending_ = std::move(rest);
            pending_off_ = 0;
            head.resize(end);
            if (head.size() > max_bytes) too_large = true;
            return !too_large;
        }
        if (head.size() > max_bytes) {
            too_large = true;
            return false;
        }
    }
}

}   // namespace motex::server
