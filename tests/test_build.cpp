// The build job's threads (core/offline/build.h, core/offline/job_threads.h): a progress refusal
// during encoding ends the build with Cancelled, and an exception from the callback reaches the
// caller, whatever the thread count.
#include <catch2/catch.hpp>
#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>

#include "core/offline/build.h"
#include "core/offline/job_threads.h"
#include "core/tools/demo.h"

using namespace motex;

namespace {

BuildParams with_threads(int threads) {
    BuildParams p;
    p.threads = threads;
    return p;
}

}   // namespace

TEST_CASE("build_texture: a refusal while encoding cancels the build on any thread count", "[build]") {
    const MeshSequence seq = make_demo("flag", 24);
    for (int threads : {1, 2, 4}) {
        CAPTURE(threads);
        std::atomic<int> encoded{0};
        CHECK_THROWS_AS(
            build_texture(seq, with_threads(threads),
                          [&](std::string_view stage, double, double) { return stage != "encode" || ++encoded < 5; }),
            Cancelled);
        // Workers stop at their next frame: at most one more call per other thread.
        CHECK(encoded.load() >= 5);
        CHECK(encoded.load() < 5 + threads);
    }
}

TEST_CASE("build_texture: an exception from the progress callback while encoding reaches the caller", "[build]") {
    const MeshSequence seq = make_demo("flag", 24);
    for (int threads : {1, 2}) {
        CAPTURE(threads);
        CHECK_THROWS_WITH(build_texture(seq, with_threads(threads),
                                        [](std::string_view stage, double done, double) -> bool {
                                            if (stage == "encode" && done >= 3) throw std::runtime_error("boom");
                                            return true;
                                        }),
                          "boom");
    }
}

TEST_CASE("JobThreads: the first failure wins over later ones and over a cancel", "[build]") {
    JobThreads job(3);
    CHECK(job.count() == 3);
    std::atomic<int> turn{0};
    CHECK_THROWS_WITH(job.run([&] {
        const int me = turn++;
        if (me == 0) job.fail(std::make_exception_ptr(std::runtime_error("first")));
        // The others wait until the first has failed, then fail or cancel after it.
        while (!job.stopped()) std::this_thread::yield();
        if (me == 1) job.fail(std::make_exception_ptr(std::runtime_error("second")));
        if (me == 2) job.cancel();
    }),
                      "first");
    CHECK(JobThreads(0).count() >= 1);
}
