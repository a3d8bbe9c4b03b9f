// One non-blocking send for every writer of a client socket (SocketStream for worker threads,
// PacedStream for the pacers): what to do when the kernel's buffer is full differs (wait for the
// socket under the writer gate, or queue and return to the event loop), the send loop does not.
#pragma once
#include <cerrno>
#include <cstddef>
#include <sys/socket.h>
#include <sys/uio.h>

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
inline SendResult send_nonblocking(int fd, const void* data, size_t size, int flags = 0) {
    SendResult r;
    const char* p = static_cast<const char*>(data);
    while (r.sent < size) {
        const ssize_t n = ::send(fd, p + r.sent, size - r.sent, flags | MSG_DONTWAIT | MSG_NOSIGNAL);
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

// One sendmsg over `count` iovecs (at most IOV_MAX): as much as the socket takes now, EINTR
// retried, never blocking or raising SIGPIPE. Unlike send_nonblocking it does not loop: a short
// send is Done with fewer bytes, and the caller advances its iovecs (`v` is not changed) and
// calls again, which then finds out whether the socket is full.
inline SendResult send_gather_nonblocking(int fd, const iovec* v, size_t count) {
    size_t total = 0;
    for (size_t i = 0; i < count; ++i) total += v[i].iov_len;
    SendResult r;
    msghdr m{};
    m.msg_iov = const_cast<iovec*>(v);
    m.msg_iovlen = count;
    for (;;) {
        const ssize_t n = ::sendmsg(fd, &m, MSG_DONTWAIT | MSG_NOSIGNAL);
        if (n >= 0) {
            r.sent = size_t(n);
            // Short but not refused: the next call finds out whether the socket is full.
            if (r.sent < total && n == 0) r.status = SendStatus::WouldBlock;
            return r;
        }
        if (errno == EINTR) continue;
        r.status = errno == EAGAIN || errno == EWOULDBLOCK ? SendStatus::WouldBlock : SendStatus::Failed;
        return r;
    }
}

}   // namespace motex::server
