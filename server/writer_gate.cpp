#include "server/writer_gate.h"

#include <algorithm>
#include <poll.h>

#include "server/connection_context.h"
#include "server/socket_stream.h"

namespace motex::server {

namespace {
// The gate whose slot this connection's writer holds, if any.
WriterGate*& held_gate() { return ConnectionContext::current().held_gate; }
}   // namespace

WriterGate::WriterGate(size_t slots, std::chrono::milliseconds grace)
    : unlimited_(slots == 0), grace_ms_(int(grace.count())), free_(slots) {}

WriterGate::~WriterGate() {
    for (Waiter* w = head_; w;) {   // only async ones can be left: a thread's waiter blocks its thread
        Waiter* next = w->next;
        if (w->async) delete w;
        w = next;
    }
}

WriterGate::Hold::Hold(WriterGate* gate)
    : held_(held_gate()), gate_(gate && !gate->unlimited_ && held_ != gate ? gate : nullptr) {
    if (!gate_) return;
    gate_->acquire();
    held_ = gate_;
}

WriterGate::Hold::~Hold() {
    if (!gate_ || held_ != gate_) return;   // wait_writable gave the slot up for a dead client
    held_ = nullptr;
    gate_->release();
}

void WriterGate::acquire() {
    std::unique_lock lock(mutex_);
    if (free_ > 0 && !head_) {
        --free_;
        return;
    }
    Waiter w;
    (tail_ ? tail_->next : head_) = &w;
    tail_ = &w;
    ++waiting_;
    w.cv.wait(lock, [&] { return w.granted; });   // release() unlinked us and handed us its slot
}

bool WriterGate::acquire_async(std::function<void()> granted) {
    std::lock_guard lock(mutex_);
    if (free_ > 0 && !head_) {
        --free_;
        return true;
    }
    auto* w = new Waiter;
    w->async = std::move(granted);
    (tail_ ? tail_->next : head_) = w;
    tail_ = w;
    ++waiting_;
    return false;
}

bool WriterGate::try_acquire() {
    std::lock_guard lock(mutex_);
    if (free_ == 0 || head_) return false;
    --free_;
    return true;
}

void WriterGate::release() {
    std::unique_lock lock(mutex_);
    if (!head_) {
        ++free_;
        return;
    }
    Waiter* w = head_;
    head_ = w->next;
    if (!head_) tail_ = nullptr;
    --waiting_;
    if (w->async) {   // an event loop's: told outside the lock (its callback takes the loop's lock)
        lock.unlock();
        std::function<void()> granted = std::move(w->async);
        delete w;
        granted();
        return;
    }
    w->granted = true;
    w->cv.notify_one();   // under the lock: w lives on its thread's stack until it wakes
}

size_t WriterGate::waiting() const {
    std::lock_guard lock(mutex_);
    return waiting_;
}

void WriterGate::take_back(WriterGate* gate, WriterGate*& held) {
    if (!gate || held) return;
    gate->acquire();
    held = gate;
}

int WriterGate::wait_writable(int sock, int timeout_ms) { return wait_writable(sock, timeout_ms, held_gate()); }

int WriterGate::wait_writable(int sock, int timeout_ms, WriterGate*& held) {
    WriterGate* gate = held;
    if (!gate || timeout_ms <= gate->grace_ms_) return poll_socket(sock, POLLOUT, timeout_ms);
    int r = poll_socket(sock, POLLOUT, gate->grace_ms_);
    if (r != 0) return r;
    // A slow reader: let the next writer go while this socket drains.
    gate->release();
    held = nullptr;
    r = poll_socket(sock, POLLOUT, timeout_ms - gate->grace_ms_);
    if (r <= 0) return r;   // stalled or gone: the write fails, no need to queue again
    gate->acquire();
    held = gate;
    return r;
}

}   // namespace motex::server
