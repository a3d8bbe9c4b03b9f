// Raw HTTP over a loopback socket, for requests httplib::Client will not send (chunked bodies
// of any size, hundreds of headers, slow heads) and answers it would not show as sent.
#pragma once
#include <arpa/inet.h>
#include <cctype>
#include <cstdint>
#include <sys/types.h>
#include <chrono>
#include <cstring>
#include <fstream>
#include <netinet/in.h>
#include <poll.h>
#include <string>
#include <sys/socket.h>
#include <unistd.h>

namespace motex::test {

class RawConn {
public:
    // `rcvbuf` > 0: the socket's receive buffer, set before connecting (set after, a window that
    // never reaches one MSS stalls the sender on zero-window probes for seconds).
    explicit RawConn(int port, int rcvbuf = 0) {
        fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
        if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_port = htons(uint16_t(port));
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        ok_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    }
    ~RawConn() {
        if (fd_ >= 0) ::close(fd_);
    }
    RawConn(const RawConn&) = delete;
    RawConn& operator=(const RawConn&) = delete;
    bool ok() const { return ok_; }
    int fd() const { return fd_; }

    // False once the peer stopped taking bytes.
    bool send(const std::string& s) {
        size_t done = 0;
        while (done < s.size()) {
            ssize_t n = ::send(fd_, s.data() + done, s.size() - done, MSG_NOSIGNAL);
            if (n <= 0) return false;
            done += size_t(n);
        }
        return true;
    }
    // Something to read (an answer, or the close) within `ms`.
    bool readable(int ms) const {
        pollfd p{fd_, POLLIN, 0};
        return ::poll(&p, 1, ms) > 0;
    }
    // Everything until the peer closes, `limit` bytes, or `timeout_ms` without data.
    std::string read_all(int timeout_ms = 5000, size_t limit = size_t(64) << 20) {
        std::string out;
        char buf[65536];
        while (out.size() < limit && readable(timeout_ms)) {
            ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
            if (n <= 0) break;
            out.append(buf, size_t(n));
        }
        return out;
    }

private:
    int fd_ = -1;
    bool ok_ = false;
};

struct RawResponse {
    int status = 0;
    std::string head, body;
    std::string header(const std::string& name) const {
        // Case-insensitive search of "\r\nName: value".
        std::string lower_head = head, key = "\r\n" + name + ":";
        for (auto& c : lower_head) c = char(std::tolower(static_cast<unsigned char>(c)));
        for (auto& c : key) c = char(std::tolower(static_cast<unsigned char>(c)));
        auto p = lower_head.find(key);
        if (p == std::string::npos) return {};
        p += key.size();
        auto e = head.find("\r\n", p);
        std::string v = head.substr(p, e - p);
        while (!v.empty() && v.front() == ' ') v.erase(0, 1);
        return v;
    }
};

inline RawResponse parse_raw(const std::string& raw) {
    RawResponse r;
    auto e = raw.find("\r\n\r\n");
    if (raw.rfind("HTTP/1.1 ", 0) != 0 || e == std::string::npos) return r;
    r.status = std::stoi(raw.substr(9, 3));
    r.head = raw.substr(0, e);
    r.body = raw.substr(e + 4);
    return r;
}

// Peak resident memory (VmHWM) of a process, bytes.
inline uint64_t peak_rss(pid_t pid) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
    return 0;
}

}   // namespace motex::test
