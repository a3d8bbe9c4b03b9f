#include "server/socket_stream.h"

#include <algorithm>
#include <arpa/inet.h>
#include <cerrno>
#include <cstring>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include "server/connection_context.h"
#include "server/send_nonblocking.h"
#include "server/writer_gate.h"

namespace motex::server {

namespace {

int to_ms(std::chrono::microseconds t) { return int(std::max<int64_t>(1, (t.count() + 999) / 1000)); }

void address_of(const sockaddr_storage& a, std::string& ip, int& port) {
    char text[INET6_ADDRSTRLEN] = "";
    if (a.ss_family == AF_INET) {
        auto& v4 = reinterpret_cast<const sockaddr_in&>(a);
        inet_ntop(AF_INET, &v4.sin_addr, text, sizeof text);
        port = ntohs(v4.sin_port);
    } else if (a.ss_family == AF_INET6) {
        auto& v6 = reinterpret_cast<const sockaddr_in6&>(a);
        inet_ntop(AF_INET6, &v6.sin6_addr, text, sizeof text);
        port = ntohs(v6.sin6_port);
    }
    ip = text;
}

}   // namespace

int poll_socket(int sock, short events, int timeout_ms) {
    pollfd p{sock, events, 0};
    int r;
    do {
        r = ::poll(&p, 1, timeout_ms);
    } while (r < 0 && errno == EINTR);
    return r;
}

SocketStream::SocketStream(int sock, std::chrono::microseconds read_timeout, std::chrono::microseconds write_timeout,
                           ConnectionContext* conn)
    : conn_(conn ? conn : &ConnectionContext::current()),
      sock_(sock),
      read_timeout_ms_(to_ms(read_timeout)),
      write_timeout_ms_(to_ms(write_timeout)) {}

bool SocketStream::is_readable() const { return ready_to_read() || poll_socket(sock_, POLLIN, read_timeout_ms_) > 0; }

bool SocketStream::is_writable() const { return poll_socket(sock_, POLLOUT, write_timeout_ms_) > 0; }

void SocketStream::push_head(std::string head, uint64_t body_cap, bool* over) {
    head_left_ = head.size();
    head.append(pending_, pending_off_, std::string::npos);
    pending_ = std::move(head);
    pending_off_ = 0;
    body_left_ = body_cap;
    over_ = over;
}

ssize_t SocketStream::read(char* ptr, size_t size) {
    if (body_left_ != UINT64_MAX) {
        // Head bytes are free; body bytes count against the cap.
        const uint64_t allowed = head_left_ + body_left_;
        if (allowed == 0) {
            if (over_) *over_ = true;
            return -1;
        }
        size = size_t(std::min<uint64_t>(size, allowed));
    }
    ssize_t n = read_raw(ptr, size);
    if (n > 0) {
        size_t body = size_t(n);
        const size_t h = std::min(head_left_, body);
        head_left_ -= h;
        body -= h;
        if (body_left_ != UINT64_MAX) body_left_ -= body;
    }
    return n;
}

ssize_t SocketStream::read_raw(char* ptr, size_t size) {
    if (pending_off_ < pending_.size()) {
        size_t n = std::min(size, pending_.size() - pending_off_);
        std::memcpy(ptr, pending_.data() + pending_off_, n);
        pending_off_ += n;
        if (pending_off_ == pending_.size()) {
            pending_.clear();
            pending_off_ = 0;
        }
        return ssize_t(n);
    }
    if (!(off_ < len_)) {
        if (!is_readable()) return -1;
        readable_ = false;
        if (size >= buf_.size()) return ::recv(sock_, ptr, size, 0);   // large reads bypass the buffer
        ssize_t n = ::recv(sock_, buf_.data(), buf_.size(), 0);
        if (n <= 0) return n;
        off_ = 0;
        len_ = size_t(n);
    }
    size_t n = std::min(size, len_ - off_);
    std::memcpy(ptr, buf_.data() + off_, n);
    off_ += n;
    return ssize_t(n);
}

ssize_t SocketStream::write(const char* ptr, size_t size) {
    // A response head with a body behind it is held for the body's first send (MSG_MORE), which
    // pushes both: one segment and one reader wake-up instead of two.
    const int flags = conn_->request.body_follows ? MSG_MORE : 0;
    conn_->request.body_follows = false;
    size_t done = 0;
    while (done < size) {
        const SendResult r = send_nonblocking(sock_, ptr + done, size - done, flags);
        done += r.sent;
        if (r.status == SendStatus::Failed) return -1;
        if (r.status == SendStatus::WouldBlock && wait_writable() <= 0) return -1;   // stalled reader
    }
    return ssize_t(done);
}

int SocketStream::wait_writable() {
    constexpr int kBackloggedStallMs = 1000;
    // A frames response gives up its writer slot while its reader stalls (server/writer_gate.h)
    // and takes it back when the reader does; waited here in slices to look at the pool between.
    WriterGate* const gate = conn_->held_gate;
    for (int left = write_timeout_ms_;;) {
        const int slice = conn_->pool_backlog ? std::min(left, kBackloggedStallMs) : left;
        const int r = WriterGate::wait_writable(sock_, slice, conn_->held_gate);
        if (r != 0) {
            if (r > 0) WriterGate::take_back(gate, conn_->held_gate);   // given up in an earlier slice
            return r;
        }
        left -= slice;
        if (left <= 0 || conn_->pool_backlog->load(std::memory_order_relaxed) > 0) return 0;
    }
}

// httplib asks for both addresses on every request; a keep-alive loop asks the kernel once.
void SocketStream::get_remote_ip_and_port(std::string& ip, int& port) const { address(true, remote_, ip, port); }

void SocketStream::get_local_ip_and_port(std::string& ip, int& port) const { address(false, local_, ip, port); }

void SocketStream::address(bool peer, Address& known, std::string& ip, int& port) const {
    if (known.port < 0) {
        sockaddr_storage a{};
        socklen_t len = sizeof a;
        known.port = 0;
        auto* sa = reinterpret_cast<sockaddr*>(&a);
        if ((peer ? ::getpeername(sock_, sa, &len) : ::getsockname(sock_, sa, &len)) == 0)
            address_of(a, known.ip, known.port);
    }
    ip = known.ip;
    port = known.port;
}

}   // namespace motex::server
