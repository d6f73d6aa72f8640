// parallelFor: every index once, per-worker indices in range, and on failure the exception of the
// lowest failing index with every index below it run -- whatever the thread count.
#include "eigenpack/core/ParallelFor.h"

#include <atomic>
#include <gtest/gtest.h>
#include <stdexcept>
#include <string>
#include <vector>

using namespace eigenpack;

namespace {

// Runs 200 items on `threads` threads, failing at every index in `failing`; returns the message
// caught on the calling thread ("" when nothing was thrown) and which items ran.
std::string runFailing(int threads, const std::vector<size_t>& failing, std::vector<int>& ran) {
    ran.assign(200, 0);
    try {
        parallelFor(
            ran.size(),
            [&](size_t i, int worker) {
                EXPECT_GE(worker, 0);
                EXPECT_LT(worker, parallelThreads(threads));
                ran[i] = 1;
                for (size_t f : failing)
                    if (i == f) throw std::runtime_error("item " + std::to_string(i));
            },
            threads);
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(ParallelFor, RunsEveryIndexOnceOnOneAndManyThreads) {
    for (int threads : {1, 2, 7, 0}) {
        std::vector<std::atomic<int>> calls(1000);
        parallelFor(
            calls.size(), [&](size_t i, int) { ++calls[i]; }, threads);
        for (size_t i = 0; i < calls.size(); ++i)
            ASSERT_EQ(calls[i].load(), 1) << "index " << i << ", " << threads << " threads";
    }
    int none = 0;
    parallelFor(
        0, [&](size_t, int) { ++none; }, 4);
    EXPECT_EQ(none, 0);
}

TEST(ParallelFor, OneThreadRunsInOrderOnTheCaller) {
    std::vector<size_t> order;
    parallelFor(
        50,
        [&](size_t i, int worker) {
            EXPECT_EQ(worker, 0);
            order.push_back(i);
        },
        1);
    ASSERT_EQ(order.size(), 50u);
    for (size_t i = 0; i < order.size(); ++i)
        EXPECT_EQ(order[i], i);
}

TEST(ParallelFor, RethrowsTheLowestFailingIndexAfterRunningEverythingBelowIt) {
    for (int threads : {1, 2, 8}) {
        for (int repeat = 0; repeat < 20; ++repeat) {
            std::vector<int> ran;
            // The later failures sit where another thread is likely to hit them first.
            EXPECT_EQ(runFailing(threads, {150, 37, 38, 120}, ran), "item 37") << threads << " threads";
            for (size_t i = 0; i < 37; ++i)
                ASSERT_EQ(ran[i], 1) << "item " << i << " below the failure did not run (" << threads
                                     << " threads)";
        }
    }
    std::vector<int> ran;
    EXPECT_EQ(runFailing(4, {}, ran), "");
    EXPECT_EQ(runFailing(4, {199}, ran), "item 199");
}
