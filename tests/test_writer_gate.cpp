// server/writer_gate.h: FIFO hand-off of a bounded number of writer slots, and a writer whose
// socket stays full giving its slot away meanwhile.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <mutex>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "server/writer_gate.h"

using namespace motex::server;
using namespace std::chrono_literals;

namespace {

void wait_for_waiters(const WriterGate& gate, size_t n) {
    for (int i = 0; i < 2000 && gate.waiting() < n; ++i) std::this_thread::sleep_for(1ms);
    REQUIRE(gate.waiting() == n);
}

}   // namespace

TEST_CASE("writer gate: slots are handed to waiters in arrival order") {
    WriterGate gate(1);
    std::mutex m;
    std::vector<int> order;
    std::vector<std::thread> threads;
    {
        WriterGate::Hold first(&gate);
        for (int i = 0; i < 4; ++i) {
            threads.emplace_back([&, i] {
                WriterGate::Hold h(&gate);
                std::lock_guard lock(m);
                order.push_back(i);
            });
            wait_for_waiters(gate, size_t(i) + 1);   // queue them in a known order
        }
    }
    for (auto& t : threads) t.join();
    CHECK(order == std::vector<int>{0, 1, 2, 3});
    CHECK(gate.waiting() == 0);
}

TEST_CASE("writer gate: 0 slots means no limit, and a null gate holds nothing") {
    WriterGate gate(0);
    WriterGate::Hold a(&gate), b(&gate), c(&gate);
    WriterGate::Hold none(nullptr);
    CHECK(gate.waiting() == 0);
}

TEST_CASE("writer gate: a writer blocked on a full socket lets the next writer go") {
    WriterGate gate(1, 20ms);
    int sv[2];
    REQUIRE(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv) == 0);
    // Fill sv[0] so that it is not writable until the other end reads.
    std::vector<char> chunk(1 << 16, 'x');
    while (::send(sv[0], chunk.data(), chunk.size(), MSG_DONTWAIT) > 0) {}

    std::atomic<bool> second_wrote{false}, slow_holds{false};
    std::thread slow([&] {
        WriterGate::Hold h(&gate);
        slow_holds = true;
        int r = WriterGate::wait_writable(sv[0], 2000);   // drained by the main thread below
        CHECK(r > 0);
        CHECK(second_wrote.load());   // the slot went to the other writer meanwhile
    });
    while (!slow_holds) std::this_thread::sleep_for(1ms);
    {
        WriterGate::Hold h(&gate);   // gets the slot once the slow writer's grace is over
        second_wrote = true;
    }
    std::vector<char> sink(1 << 20);
    while (::recv(sv[1], sink.data(), sink.size(), MSG_DONTWAIT) > 0) {}
    slow.join();
    ::close(sv[0]);
    ::close(sv[1]);
}

TEST_CASE("writer gate: a writer whose reader stalls past the timeout fails without queueing again") {
    WriterGate gate(1, 10ms);
    int sv[2];
    REQUIRE(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv) == 0);
    std::vector<char> chunk(1 << 16, 'x');
    while (::send(sv[0], chunk.data(), chunk.size(), MSG_DONTWAIT) > 0) {}
    {
        WriterGate::Hold h(&gate);
        CHECK(WriterGate::wait_writable(sv[0], 60) == 0);   // nobody reads sv[1]
    }
    // The slot was returned exactly once: one writer gets it at once, a second one waits.
    std::thread t;
    {
        WriterGate::Hold a(&gate);
        t = std::thread([&] { WriterGate::Hold b(&gate); });
        wait_for_waiters(gate, 1);
    }
    t.join();
    CHECK(gate.waiting() == 0);
    ::close(sv[0]);
    ::close(sv[1]);
}
