#include "bench/load/epoll_client.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "bench/load/common.h"
#include "proto/stream.h"

namespace motex::bench {

void Worker::run() {
    ep_ = epoll_create1(EPOLL_CLOEXEC);
    conns_.resize(size_t(count_));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(uint16_t(srv_.port));
    inet_pton(AF_INET, srv_.host.c_str(), &addr.sin_addr);
    const double rate = o_.connect_rate / double(o_.client_threads);   // per thread
    const int64_t t0 = now_ns();
    int opened = 0;
    bool reported = false;
    std::vector<epoll_event> events(1024);
    std::vector<char> buf(256 * 1024);
    while (!w_.stop.load(std::memory_order_relaxed)) {
        // Open connections at the configured rate.
        int64_t due = std::min<int64_t>(count_, int64_t(double(now_ns() - t0) / 1e9 * rate) + 1);
        while (opened < due) open_conn(opened++, addr);
        if (!reported && opened == count_) {
            reported = true;
            ready_.fetch_add(1);
        }
        int n = epoll_wait(ep_, events.data(), int(events.size()), opened < count_ ? 2 : 50);
        int64_t t = now_ns();
        for (int i = 0; i < n; ++i) {
            Conn& c = conns_[events[i].data.u32];
            if (c.state == Conn::Connecting)
                on_connected(c, events[i].events);
            else
                on_readable(c, buf, t);
        }
    }
    for (auto& c : conns_)
        if (c.fd >= 0) close(c.fd);
    close(ep_);
}

void Worker::open_conn(int i, const sockaddr_in& addr) {
    Conn& c = conns_[size_t(i)];
    c.id = first_id_ + i;
    c.fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (c.fd < 0) return fail(c, std::string("socket: ") + std::strerror(errno));
    int one = 1;
    setsockopt(c.fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    int rc = connect(c.fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
    if (rc < 0 && errno != EINPROGRESS) return fail(c, std::string("connect: ") + std::strerror(errno));
    epoll_event ev{};
    ev.events = EPOLLOUT;
    ev.data.u32 = uint32_t(i);
    epoll_ctl(ep_, EPOLL_CTL_ADD, c.fd, &ev);
}

void Worker::fail(Conn& c, const std::string& why) {
    if (c.state == Conn::Closed) return;
    if (!c.have_first)
        ++stats.failed;
    else
        ++stats.closed_early;
    if (stats.first_error.empty()) stats.first_error = "stream " + std::to_string(c.id) + ": " + why;
    c.state = Conn::Closed;
    if (c.fd >= 0) {
        epoll_ctl(ep_, EPOLL_CTL_DEL, c.fd, nullptr);
        close(c.fd);
        c.fd = -1;
    }
}

void Worker::on_connected(Conn& c, uint32_t events) {
    int err = 0;
    socklen_t len = sizeof err;
    getsockopt(c.fd, SOL_SOCKET, SO_ERROR, &err, &len);
    if (err || (events & EPOLLERR)) return fail(c, std::string("connect: ") + std::strerror(err ? err : ECONNREFUSED));
    char fps[32];
    std::snprintf(fps, sizeof fps, "%g", o_.fps);
    std::string req = "GET /v1/textures/" + texture_ + "/stream?seed=" + std::to_string(c.id + 1) + "&fps=" + fps +
        "&encoding=" + o_.encoding + (o_.batch > 1 ? "&batch=" + std::to_string(o_.batch) : "") +
        " HTTP/1.1\r\nHost: " + srv_.host + ":" + std::to_string(srv_.port) +
        "\r\nAccept: application/vnd.motex.stream\r\nConnection: close\r\n\r\n";
    ssize_t w = send(c.fd, req.data(), req.size(), MSG_NOSIGNAL);
    if (w != ssize_t(req.size())) return fail(c, "short send of the request");
    c.state = Conn::Head;
    ++stats.connected;
    epoll_event ev{};
    ev.events = EPOLLIN | EPOLLRDHUP;
    ev.data.u32 = uint32_t(&c - conns_.data());
    epoll_ctl(ep_, EPOLL_CTL_MOD, c.fd, &ev);
}

void Worker::on_readable(Conn& c, std::vector<char>& buf, int64_t t) {
    if (c.state == Conn::Closed) return;
    ssize_t r = recv(c.fd, buf.data(), buf.size(), 0);
    if (r == 0) return fail(c, "connection closed by the server");
    if (r < 0) {
        if (errno == EAGAIN || errno == EINTR) return;
        return fail(c, std::string("recv: ") + std::strerror(errno));
    }
    const bool in_window = t >= w_.begin.load(std::memory_order_relaxed) && t < w_.end.load(std::memory_order_relaxed);
    if (in_window) stats.bytes += uint64_t(r);
    const char* p = buf.data();
    const char* e = p + r;
    while (p < e && c.state != Conn::Closed) {
        switch (c.state) {
            case Conn::Head: {
                size_t take = size_t(e - p);
                size_t old = c.head.size();
                c.head.append(p, take);
                auto end = c.head.find("\r\n\r\n");
                if (end == std::string::npos) {
                    if (c.head.size() > 16384) return fail(c, "response head over 16 KiB");
                    p = e;
                    break;
                }
                p += (end + 4) - old;
                std::string head = c.head.substr(0, end);
                c.head.clear();
                int status = 0;
                std::sscanf(head.c_str(), "HTTP/1.%*d %d", &status);
                if (status != 200) {
                    ++stats.http_errors;
                    std::string body(p, size_t(e - p));
                    return fail(c, "HTTP " + std::to_string(status) + " " + body.substr(0, 200));
                }
                std::string lower = head;
                std::transform(lower.begin(), lower.end(), lower.begin(),
                               [](unsigned char ch) { return std::tolower(ch); });
                if (lower.find("transfer-encoding: chunked") == std::string::npos)
                    return fail(c, "the response is not chunked");
                c.state = Conn::ChunkSize;
                break;
            }
            case Conn::ChunkSize: {
                const char* nl = static_cast<const char*>(std::memchr(p, '\n', size_t(e - p)));
                if (!nl) {
                    c.head.append(p, size_t(e - p));
                    p = e;
                    break;
                }
                c.head.append(p, size_t(nl - p));
                p = nl + 1;
                uint64_t size = std::strtoull(c.head.c_str(), nullptr, 16);
                c.head.clear();
                if (size == 0) return fail(c, "the stream ended");
                c.chunk_left = size;
                c.state = Conn::ChunkData;
                break;
            }
            case Conn::ChunkData: {
                size_t take = size_t(std::min<uint64_t>(c.chunk_left, uint64_t(e - p)));
                parse_stream(c, reinterpret_cast<const uint8_t*>(p), take, t, in_window);
                p += take;
                c.chunk_left -= take;
                if (c.chunk_left == 0) {
                    c.state = Conn::ChunkCrlf;
                    c.chunk_crlf_left = 2;
                }
                break;
            }
            case Conn::ChunkCrlf: {
                int take = int(std::min<ptrdiff_t>(c.chunk_crlf_left, e - p));
                p += take;
                c.chunk_crlf_left -= take;
                if (c.chunk_crlf_left == 0) c.state = Conn::ChunkSize;
                break;
            }
            default: p = e;
        }
    }
}

// Walks the motex stream bytes; only FRAME indices are read.
void Worker::parse_stream(Conn& c, const uint8_t* p, size_t n, int64_t t, bool in_window) {
    while (n > 0 && c.state != Conn::Closed) {
        if (!c.preamble) {
            size_t take = std::min<size_t>(n, 8 - c.hdr_len);
            std::memcpy(c.hdr + c.hdr_len, p, take);
            c.hdr_len += uint32_t(take);
            p += take;
            n -= take;
            if (c.hdr_len == 8) {
                if (std::memcmp(c.hdr, proto::kMagic, 4) != 0) return fail(c, "bad magic");
                c.preamble = true;
                c.hdr_len = 0;
            }
            continue;
        }
        if (c.payload_left == 0 && c.hdr_len < 8) {
            size_t take = std::min<size_t>(n, 8 - c.hdr_len);
            std::memcpy(c.hdr + c.hdr_len, p, take);
            c.hdr_len += uint32_t(take);
            p += take;
            n -= take;
            if (c.hdr_len < 8) continue;
            c.payload_left = proto::le::get32(c.hdr);
            c.type = proto::le::get16(c.hdr + 4);
            c.idx_len = 0;
            if (c.payload_left > proto::kMaxPayload) return fail(c, "message over 64 MiB");
            if (c.payload_left == 0) {
                c.hdr_len = 0;
                on_message_end(c, t, in_window);
            }
            continue;
        }
        size_t take = size_t(std::min<uint64_t>(n, c.payload_left));
        if (c.type == uint16_t(proto::MsgType::Frame) && c.idx_len < 8) {
            size_t k = std::min<size_t>(take, 8 - c.idx_len);
            std::memcpy(c.idx + c.idx_len, p, k);
            c.idx_len += uint32_t(k);
        }
        p += take;
        n -= take;
        c.payload_left -= take;
        if (c.payload_left == 0) {
            c.hdr_len = 0;
            on_message_end(c, t, in_window);
        }
    }
}

void Worker::on_message_end(Conn& c, int64_t t, bool in_window) {
    if (c.type == uint16_t(proto::MsgType::End) || c.type == uint16_t(proto::MsgType::Error))
        return fail(c, c.type == uint16_t(proto::MsgType::End) ? "END" : "ERROR message");
    if (c.type != uint16_t(proto::MsgType::Frame) || c.idx_len < 8) return;
    uint64_t index = proto::le::get64(c.idx);
    if (!c.have_first) {
        c.have_first = true;
        c.first_ns = t;
        c.first_index = index;
    }
    if (!in_window) return;
    double ideal_ns = double(index - c.first_index) / o_.fps * 1e9;
    double late_ms = (double(t - c.first_ns) - ideal_ns) / 1e6;
    stats.lateness_ms.push_back(float(std::max(0.0, late_ms)));
    ++stats.frames;
    ++c.frames_in_window;
}

}   // namespace motex::bench
