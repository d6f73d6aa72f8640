#include "eigenpack/core/SpeedBench.h"

#include "eigenpack/core/ParallelFor.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

namespace eigenpack {

namespace {

// 8 independent 64-bit accumulators: integer adds vectorise without -ffast-math, so the loop is
// load-bound (the point of a STREAM "read" kernel).
uint64_t sumWords(const uint64_t* p, size_t n) {
    uint64_t acc[8] = {};
    size_t i = 0;
    for (; i + 8 <= n; i += 8)
        for (int l = 0; l < 8; ++l)
            acc[l] += p[i + size_t(l)];
    for (; i < n; ++i)
        acc[0] += p[i];
    uint64_t s = 0;
    for (uint64_t a : acc)
        s += a;
    return s;
}

} // namespace

double measureReadBandwidth(int threads, size_t bytes, int repeats) {
    const int n = parallelThreads(threads);
    const size_t words = bytes / 8;
    std::unique_ptr<uint64_t[]> buffer(new uint64_t[words]);
    // One slice of the buffer per thread. First touch from the threads that read, so pages sit near them.
    auto slices = [&](auto&& body) {
        parallelFor(
            size_t(n), [&](size_t t, int) { body(t, t * words / size_t(n), (t + 1) * words / size_t(n)); },
            n);
    };
    slices([&](size_t, size_t a, size_t b) {
        for (size_t i = a; i < b; ++i)
            buffer[i] = i;
    });
    double best = 0;
    std::vector<uint64_t> sink(static_cast<size_t>(n), 0);
    for (int r = 0; r < repeats; ++r) {
        const auto start = std::chrono::steady_clock::now();
        slices([&](size_t t, size_t a, size_t b) { sink[t] += sumWords(buffer.get() + a, b - a); });
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        best = std::max(best, double(words * 8) / s);
    }
    // Keep the sums alive so the reads are not optimised away.
    uint64_t all = 0;
    for (uint64_t v : sink)
        all ^= v;
    if (all == 0x5eed) std::fputs("", stderr);
    return best;
}

SpeedResult benchBackend(ReconstructionBackend& backend, const RuntimePack& pack, OutputFormat format,
                         double readBandwidth, double minSeconds) {
    SpeedResult r;
    r.backend = backend.name();
    r.width = pack.imageWidth;
    r.height = pack.imageHeight;
    r.cell = pack.cellSize;
    r.k = pack.maxK;
    r.storage = pack.storage == StorageType::Float16 ? "fp16" : "fp32";
    r.output = format == OutputFormat::Float32 ? "float" : "rgba8";
    r.bytesPerFrame = pack.bytesPerFrame();
    r.readBandwidth = readBandwidth;
    // Batch size: about 50 ms of frames, from a short probe.
    backend.timeFrames(0, 3, format);
    const double probe = backend.timeFrames(0, 5, format) / 5;
    const int batch = std::max(5, int(0.05 / std::max(probe, 1e-7)));
    double best = 1e300, total = 0;
    int frames = 0;
    while (total < minSeconds || frames < 3 * batch) {
        const double s = backend.timeFrames(frames % pack.viewCount, batch, format);
        best = std::min(best, s / batch);
        total += s;
        frames += batch;
    }
    r.frames = frames;
    r.msPerFrame = best * 1e3;
    r.fps = 1.0 / best;
    r.bandwidthFraction = readBandwidth > 0 ? double(r.bytesPerFrame) * r.fps / readBandwidth : 0;
    return r;
}

std::string speedJson(const SpeedResult& r) {
    nlohmann::ordered_json j;
    j["backend"] = r.backend;
    j["width"] = r.width;
    j["height"] = r.height;
    j["cell"] = r.cell;
    j["k"] = r.k;
    j["storage"] = r.storage;
    j["output"] = r.output;
    j["frames"] = r.frames;
    j["fps"] = r.fps;
    j["ms_per_frame"] = r.msPerFrame;
    j["bytes_per_frame"] = r.bytesPerFrame;
    j["read_bandwidth_gbs"] = r.readBandwidth / 1e9;
    j["bandwidth_fraction"] = r.bandwidthFraction;
    if (r.sameSizeBandwidth > 0) {
        j["same_size_read_gbs"] = r.sameSizeBandwidth / 1e9;
        j["same_size_fraction"] = double(r.bytesPerFrame) * r.fps / r.sameSizeBandwidth;
    }
    return j.dump();
}

std::string speedLine(const SpeedResult& r) {
    char line[320];
    std::snprintf(
        line, sizeof line,
        "%-14s %4dx%-4d cell %2d k %2d %s -> %-5s %9.1f fps %8.3f ms  %6.1f MB/frame  %5.1f %% of %.1f GB/s",
        r.backend.c_str(), r.width, r.height, r.cell, r.k, r.storage.c_str(), r.output.c_str(), r.fps,
        r.msPerFrame, double(r.bytesPerFrame) / 1e6, 100.0 * r.bandwidthFraction, r.readBandwidth / 1e9);
    std::string out = line;
    if (r.sameSizeBandwidth > 0) {
        std::snprintf(line, sizeof line, " (%.0f %% of a same-size re-read, %.1f GB/s)",
                      100.0 * double(r.bytesPerFrame) * r.fps / r.sameSizeBandwidth,
                      r.sameSizeBandwidth / 1e9);
        out += line;
    }
    return out;
}

} // namespace eigenpack
