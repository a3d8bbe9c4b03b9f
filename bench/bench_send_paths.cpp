// bench_send_paths: what it costs the sender and the reader, in CPU time, to put one frames body
// through loopback TCP by each of the ways a server can (issue 14: motexd's gathered sendmsg
// against nginx's sendfile). The body is shaped like the flag's frames?n=300: `--frames` FRAME
// messages, each a `--prefix`-byte prefix motexd writes per request and a `--payload`-byte
// payload that lives elsewhere (the .mtex mmap, the MorphCache). A blocking sender and a reader
// thread that reads 64 KiB at a time; CPU time of each thread (CLOCK_THREAD_CPUTIME_ID) a body.
// Every path is timed in the same run, and each row gives its ratio to one contiguous send().
//
//   bench_send_paths [--frames 300] [--prefix 36] [--payload 2632] [--bodies 2000] [--runs 3]
//
// Paths:
//   gather        sendmsg of 2 iovecs a frame (what motexd sends for a recorded body)
//   gather, one   the same iovecs over one contiguous buffer (the cost of the iovec count alone)
//   flat          one send() of a contiguous buffer (a cached body; the baseline)
//   memcpy+flat   copying the parts into one buffer, then one send()
//   vmsplice      vmsplice of the iovecs into a pipe, splice to the socket (no copy in the sender)
//   sendfile      sendfile() of the body from a memfd (nginx's path for a static file)
#include <algorithm>
#include <arpa/inet.h>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <functional>
#include <netinet/in.h>
#include <stdexcept>
#include <string>
#include <sys/mman.h>
#include <sys/sendfile.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "bench/markdown_table.h"

namespace {

double thread_cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + double(t.tv_nsec) * 1e-9;
}

[[noreturn]] void fail(const char* what) {
    std::perror(what);
    std::exit(1);
}

// Drops the first `n` bytes of `v` from index `i` on (a short write's bookkeeping).
void advance(std::vector<iovec>& v, size_t& i, size_t n) {
    while (n > 0) {
        if (n >= v[i].iov_len) {
            n -= v[i].iov_len;
            ++i;
        } else {
            v[i].iov_base = static_cast<char*>(v[i].iov_base) + n;
            v[i].iov_len -= n;
            n = 0;
        }
    }
}

void send_all(int s, const char* p, size_t n) {
    while (n > 0) {
        const ssize_t k = ::send(s, p, n, MSG_NOSIGNAL);
        if (k <= 0) fail("send");
        p += k;
        n -= size_t(k);
    }
}

void sendmsg_all(int s, std::vector<iovec> v) {
    for (size_t i = 0; i < v.size();) {
        msghdr m{};
        m.msg_iov = &v[i];
        m.msg_iovlen = std::min<size_t>(IOV_MAX, v.size() - i);
        const ssize_t k = ::sendmsg(s, &m, MSG_NOSIGNAL);
        if (k <= 0) fail("sendmsg");
        advance(v, i, size_t(k));
    }
}

struct Body {
    std::vector<char> payloads;   // 64 distinct payloads, as a clip's frames are reused
    std::vector<char> prefixes;
    std::vector<iovec> parts;   // prefix, payload, prefix, payload, ...
    std::vector<char> flat;     // the same bytes, contiguous
    std::vector<iovec> flat_parts;
    size_t length = 0;
};

Body make_body(int frames, size_t prefix, size_t payload) {
    Body b;
    b.payloads.resize(64 * payload);
    for (size_t i = 0; i < b.payloads.size(); ++i) b.payloads[i] = char(i * 2654435761u >> 24);
    b.prefixes.assign(size_t(frames) * prefix, 'p');
    for (int f = 0; f < frames; ++f) {
        b.parts.push_back({b.prefixes.data() + size_t(f) * prefix, prefix});
        b.parts.push_back({b.payloads.data() + size_t(f % 64) * payload, payload});
    }
    for (const iovec& v : b.parts) b.length += v.iov_len;
    b.flat.resize(b.length);
    size_t off = 0;
    for (const iovec& v : b.parts) {
        std::memcpy(b.flat.data() + off, v.iov_base, v.iov_len);
        b.flat_parts.push_back({b.flat.data() + off, v.iov_len});
        off += v.iov_len;
    }
    return b;
}

struct Cost {
    double sender_us = 0;
    double reader_us = 0;
};

// One loopback connection; `send_body(socket)` is called `bodies` times; a reader thread takes
// every byte.
Cost measure(const Body& b, int bodies, const std::function<void(int)>& send_body) {
    const int ls = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t al = sizeof a;
    if (ls < 0 || ::bind(ls, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(ls, 1) != 0 ||
        ::getsockname(ls, reinterpret_cast<sockaddr*>(&a), &al) != 0)
        fail("listen");
    Cost c;
    std::thread reader([&] {
        const int s = ::socket(AF_INET, SOCK_STREAM, 0);
        if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) fail("connect");
        std::vector<char> buf(size_t(1) << 16);
        const size_t total = size_t(bodies) * b.length;
        const double t0 = thread_cpu_seconds();
        for (size_t got = 0; got < total;) {
            const ssize_t n = ::read(s, buf.data(), buf.size());
            if (n <= 0) fail("read");
            got += size_t(n);
        }
        c.reader_us = 1e6 * (thread_cpu_seconds() - t0) / bodies;
        ::close(s);
    });
    const int s = ::accept(ls, nullptr, nullptr);
    if (s < 0) fail("accept");
    const double t0 = thread_cpu_seconds();
    for (int i = 0; i < bodies; ++i) send_body(s);
    c.sender_us = 1e6 * (thread_cpu_seconds() - t0) / bodies;
    reader.join();
    ::close(s);
    ::close(ls);
    return c;
}

}   // namespace

int main(int argc, char** argv) {
    int frames = 300, bodies = 2000, runs = 3;
    size_t prefix = 36, payload = 2632;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string o = argv[i];
        const long v = std::max(1L, std::atol(argv[i + 1]));
        if (o == "--frames")
            frames = int(v);
        else if (o == "--prefix")
            prefix = size_t(v);
        else if (o == "--payload")
            payload = size_t(v);
        else if (o == "--bodies")
            bodies = int(v);
        else if (o == "--runs")
            runs = int(v);
        else {
            std::fprintf(stderr, "bench_send_paths: unknown option %s\n", o.c_str());
            return 2;
        }
    }
    const Body b = make_body(frames, prefix, payload);
    int pipe_fds[2];
    if (::pipe(pipe_fds) != 0) fail("pipe");
    ::fcntl(pipe_fds[1], F_SETPIPE_SZ, 1 << 20);   // as many slots as an unprivileged process gets
    const size_t pipe_slots = size_t(std::max(16, ::fcntl(pipe_fds[1], F_GETPIPE_SZ) / 4096));
    const int memfd = ::memfd_create("body", 0);
    if (memfd < 0 || ::write(memfd, b.flat.data(), b.length) != ssize_t(b.length)) fail("memfd");

    std::vector<char> scratch(b.length);
    const std::vector<std::pair<const char*, std::function<void(int)>>> paths = {
        {"flat", [&](int s) { send_all(s, b.flat.data(), b.length); }},
        {"gather", [&](int s) { sendmsg_all(s, b.parts); }},
        {"gather, one buffer", [&](int s) { sendmsg_all(s, b.flat_parts); }},
        {"memcpy+flat",
         [&](int s) {
             char* o = scratch.data();
             for (const iovec& v : b.parts) o = static_cast<char*>(std::memcpy(o, v.iov_base, v.iov_len)) + v.iov_len;
             send_all(s, scratch.data(), b.length);
         }},
        {"vmsplice",
         [&](int s) {
             std::vector<iovec> v = b.parts;
             for (size_t i = 0; i < v.size();) {
                 // A pipe slot per iovec at least: half the slots leaves room for page crossings.
                 const ssize_t n = ::vmsplice(pipe_fds[1], &v[i], std::min(pipe_slots / 2, v.size() - i), 0);
                 if (n <= 0) fail("vmsplice");
                 advance(v, i, size_t(n));
                 for (size_t left = size_t(n); left > 0;) {
                     const ssize_t m = ::splice(pipe_fds[0], nullptr, s, nullptr, left, SPLICE_F_MOVE);
                     if (m <= 0) fail("splice");
                     left -= size_t(m);
                 }
             }
         }},
        {"sendfile",
         [&](int s) {
             off_t off = 0;
             while (size_t(off) < b.length)
                 if (::sendfile(s, memfd, &off, b.length - size_t(off)) <= 0) fail("sendfile");
         }},
    };

    std::printf(
        "\n%d frames of %zu + %zu bytes = %zu bytes a body, %d bodies a path, loopback TCP, "
        "pipe of %zu slots; µs of CPU a body\n\n",
        frames, prefix, payload, b.length, bodies, pipe_slots);
    motex::bench::print_table_head({"run", "path", "sender µs", "reader µs", "sender / flat", "reader / flat"},
                                   "rlrrrr");
    for (int run = 1; run <= runs; ++run) {
        Cost flat;
        for (const auto& [name, send_body] : paths) {
            const Cost c = measure(b, bodies, send_body);
            if (std::strcmp(name, "flat") == 0) flat = c;
            using motex::bench::cell;
            motex::bench::print_table_row({cell("%d", run), name, cell("%.1f", c.sender_us), cell("%.1f", c.reader_us),
                                           cell("%.2f", c.sender_us / flat.sender_us),
                                           cell("%.2f", c.reader_us / flat.reader_us)});
        }
    }
    return 0;
}
