// One non-blocking send for every writer of a client socket (SocketStream for worker threads,
// PacedStream for the pacers): what to do when the kernel's buffer is full differs (wait for the
// socket under the writer gate, or queue and return to the event loop), the send loop does not.
#pragma once
#include <cerrno>
#include <cstddef>
#include <sys/socket.h>

namespace motex::server {

enum class SendStatus {
    Done,         // every byte went to the kernel
    WouldBlock,   // the socket's send buffer is full: `sent` bytes went
    Failed,       // the peer is gone or the socket broke
};

struct SendResult {
    size_t sent = 0;
    SendStatus status = SendStatus::Done;
};

// Sends as much of [data, data + size) as the socket takes now; retries EINTR, never blocks, never
// raises SIGPIPE.
inline SendResult send_nonblocking(int fd, const void* data, size_t size) {
    SendResult r;
    const char* p = static_cast<const char*>(data);
    while (r.sent < size) {
        const ssize_t n = ::send(fd, p + r.sent, size - r.sent, MSG_DONTWAIT | MSG_NOSIGNAL);
        if (n > 0) {
            r.sent += size_t(n);
        } else if (n < 0 && errno == EINTR) {
            continue;
        } else {
            r.status = n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) ? SendStatus::WouldBlock : SendStatus::Failed;
            return r;
        }
    }
    return r;
}

}   // namespace motex::server
