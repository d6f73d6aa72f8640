// The one parallel loop of the bake, the pipeline and the tools: body(i) for i in [0, count) on a
// few threads, items handed out in increasing order. When bodies throw, the loop stops handing out
// items above the lowest failing index, finishes the ones below it, and rethrows the exception of
// the lowest failing index on the calling thread -- the same error whatever the thread count or
// timing, so a worker's eigenpack::Error reaches the CLI's one-line error instead of
// std::terminate.
#pragma once

#include <cstddef>
#include <functional>

namespace eigenpack {

// threads 0: std::thread::hardware_concurrency(); 1 (or count <= 1) runs on the calling thread.
// body(i, worker) gets the worker's index in [0, threads) for per-thread scratch.
void parallelFor(size_t count, const std::function<void(size_t index, int worker)>& body, int threads = 0);

// The thread count parallelFor uses for `threads` (0: hardware concurrency, at least 1).
int parallelThreads(int threads = 0);

} // namespace eigenpack
