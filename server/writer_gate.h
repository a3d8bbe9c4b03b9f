// At most N frames responses write their bodies at once; the others wait, in arrival order,
// before their first body byte.
//
// Why: every byte a response has written but the client has not read sits in kernel socket
// buffers (the server's send buffer and, on loopback, the client's receive buffer, both
// autotuned to megabytes). A thousand 7.4 MB pdance responses written at once pushed TCP memory
// to the tcp_mem pressure mark (sockstat mem 367k pages of 384k): the kernel shrank receive
// buffers to 128 KiB and dropped segments, and retransmissions cut throughput from 1.9 GB/s
// (64 connections) to 0.7 GB/s with timeouts. Bounding the writers bounds that memory; waiting
// writers sleep on their own condition variable, so a release wakes exactly one thread.
//
// A writer whose socket stays full for longer than a grace period (a slow or stalled reader)
// gives its slot to the next waiter and queues again once its socket drains, so slow clients
// cannot hold the gate shut. Live streams are paced and never take a slot.
//
// Bodies written by the pacers' event loops (server/pacer_body.h) cannot sleep: they queue with
// acquire_async() in the same arrival order, and the releasing thread hands them the slot by
// calling their callback.
#pragma once
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>

namespace motex::server {

class WriterGate {
public:
    // slots = 0: no limit.
    explicit WriterGate(size_t slots, std::chrono::milliseconds grace = std::chrono::milliseconds(250));
    ~WriterGate();   // frees event loops' waiters never granted
    WriterGate(const WriterGate&) = delete;
    WriterGate& operator=(const WriterGate&) = delete;

    // Holds a slot for the current connection's body writes, from construction to destruction.
    // Null gate: holds nothing.
    class Hold {
    public:
        explicit Hold(WriterGate* gate);
        ~Hold();
        Hold(const Hold&) = delete;
        Hold& operator=(const Hold&) = delete;

    private:
        WriterGate*& held_;   // the connection's held gate (server/connection_context.h)
        WriterGate* gate_;
    };

    // Waits up to timeout_ms for `sock` to take more bytes (> 0 ready, 0 timed out, < 0 error).
    // If the calling thread holds a slot and the wait outlasts the grace period, the slot goes to
    // the next waiter meanwhile and is taken back (in arrival order) before returning.
    // `held`: the connection's held gate (ConnectionContext::held_gate), passed by SocketStream;
    // the two-argument form uses the current connection's.
    static int wait_writable(int sock, int timeout_ms, WriterGate*& held);
    static int wait_writable(int sock, int timeout_ms);
    // For a caller that waits in slices (server/socket_stream.cpp): a slot one slice gave up and
    // a later one did not take back is taken back here, in arrival order, when `held` is empty.
    static void take_back(WriterGate* gate, WriterGate*& held);

    size_t waiting() const;
    bool unlimited() const { return unlimited_; }
    int grace_ms() const { return grace_ms_; }

    // For event loops: true if a slot is the caller's now; else `granted` runs later, on the
    // thread of the release() that hands the slot over. Either way the caller owes a release()
    // for it, also when it no longer wants it. Not for an unlimited gate.
    bool acquire_async(std::function<void()> granted);
    // A slot now if one is free and nobody waits (arrival order kept); owes a release(). Not for
    // an unlimited gate.
    bool try_acquire();
    void release();

private:
    struct Waiter {
        std::condition_variable cv;
        bool granted = false;
        Waiter* next = nullptr;
        std::function<void()> async;   // set: an event loop's waiter (heap-allocated, no thread waits)
    };
    void acquire();

    const bool unlimited_;
    const int grace_ms_;
    mutable std::mutex mutex_;
    size_t free_;
    size_t waiting_ = 0;
    Waiter* head_ = nullptr;   // FIFO of waiting writers (each on its own stack)
    Waiter* tail_ = nullptr;
};

}   // namespace motex::server
