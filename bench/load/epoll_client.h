// bench_load's client: a few threads with non-blocking sockets and epoll (not one thread per
// stream). Each stream is a raw HTTP/1.1 GET of /v1/textures/ID/stream?seed=i&fps=F; the
// chunked body is parsed in place and only FRAME message headers are looked at. Lateness of a
// frame = arrival time - (arrival of the stream's first frame + (index - first index) / fps),
// recorded for the frames that arrive inside the measuring window.
#pragma once
#include <netinet/in.h>

#include <atomic>
#include <climits>
#include <cstdint>
#include <string>
#include <vector>

#include "bench/load/options.h"
#include "bench/load/server.h"

namespace motex::bench {

// The measuring window [begin, end) in now_ns(), set once every stream is open; stop ends the run.
struct Window {
    std::atomic<int64_t> begin{INT64_MAX}, end{INT64_MAX};
    std::atomic<bool> stop{false};
};

// One stream: its HTTP response parser and motex message parser, and its schedule.
struct Conn {
    int fd = -1;
    int id = 0;
    enum State : uint8_t { Connecting, Head, ChunkSize, ChunkData, ChunkCrlf, Closed } state = Connecting;
    bool failed = false;
    std::string head;   // response head, then the chunk-size line
    uint64_t chunk_left = 0;
    int chunk_crlf_left = 0;
    // stream parser
    uint8_t hdr[16];
    uint32_t hdr_len = 0;   // bytes of preamble / message header gathered
    bool preamble = false;
    uint64_t payload_left = 0;
    uint16_t type = 0;
    uint8_t idx[8];
    uint32_t idx_len = 0;
    // schedule
    bool have_first = false;
    int64_t first_ns = 0;
    uint64_t first_index = 0;
    uint64_t frames_in_window = 0;
};

struct ThreadStats {
    std::vector<float> lateness_ms;
    uint64_t frames = 0, bytes = 0;
    int connected = 0, failed = 0, closed_early = 0, http_errors = 0;
    std::string first_error;
};

// One client thread's streams (ids first_id .. first_id + count - 1, seed = id + 1), opened at
// its share of --connect-rate; `ready` is incremented once all are open.
class Worker {
public:
    Worker(const Options& o, const Server& s, const std::string& texture, int first_id, int count, Window& w,
           std::atomic<int>& ready)
        : o_(o), srv_(s), texture_(texture), first_id_(first_id), count_(count), w_(w), ready_(ready) {}

    void run();   // until Window::stop

    ThreadStats stats;

private:
    void open_conn(int i, const sockaddr_in& addr);
    void fail(Conn& c, const std::string& why);
    void on_connected(Conn& c, uint32_t events);
    void on_readable(Conn& c, std::vector<char>& buf, int64_t t);
    // Walks the motex stream bytes; only FRAME indices are read.
    void parse_stream(Conn& c, const uint8_t* p, size_t n, int64_t t, bool in_window);
    void on_message_end(Conn& c, int64_t t, bool in_window);

    const Options& o_;
    const Server& srv_;
    std::string texture_;
    int first_id_, count_;
    Window& w_;
    std::atomic<int>& ready_;
    int ep_ = -1;
    std::vector<Conn> conns_;
};

}   // namespace motex::bench
