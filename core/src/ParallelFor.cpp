#include "eigenpack/core/ParallelFor.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace eigenpack {

int parallelThreads(int threads) {
    if (threads > 0) return threads;
    return int(std::max(1u, std::thread::hardware_concurrency()));
}

void parallelFor(size_t count, const std::function<void(size_t, int)>& body, int threads) {
    if (count == 0) return;
    const int n = int(std::min<size_t>(size_t(parallelThreads(threads)), count));
    if (n <= 1) {
        for (size_t i = 0; i < count; ++i)
            body(i, 0);
        return;
    }
    std::atomic<size_t> next{0};
    std::atomic<size_t> stopAt{count}; // no item at or above this index starts
    std::mutex failMutex;
    size_t failIndex = count;
    std::exception_ptr failure;
    auto work = [&](int worker) {
        for (;;) {
            const size_t i = next.fetch_add(1);
            if (i >= stopAt.load()) return;
            try {
                body(i, worker);
            } catch (...) {
                std::lock_guard<std::mutex> lock(failMutex);
                if (i < failIndex) {
                    failIndex = i;
                    failure = std::current_exception();
                    stopAt.store(i);
                }
            }
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(size_t(n) - 1);
    for (int t = 1; t < n; ++t)
        pool.emplace_back(work, t);
    work(0);
    for (std::thread& t : pool)
        t.join();
    if (failure) std::rethrow_exception(failure);
}

} // namespace eigenpack
