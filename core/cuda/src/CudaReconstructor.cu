// CUDA reconstruction of a RuntimePack view: x = row0 + sum_j s_j * row_{j+1} per tile value.
// Memory bound, so the kernel is laid out for the memory system:
//  - The work is flat: one thread per half tile (8 values), over all tiles of all blocks (a
//    device table maps each tile to its block), so no thread idles whatever the cell size.
//  - Each thread reads one 16-byte chunk (8 fp16) or two (8 fp32) per basis row; a thread pair
//    covers a tile's 32-byte (fp16) row sector, so every byte fetched is used.
//  - A batch of rows' loads (8 by default) is issued before their FMAs (memory-level
//    parallelism); the last batch is predicated, so rows past k are neither loaded nor added
//    (measured on an H200: 23 % faster than a full last batch repeating row k). The FMAs run in
//    the CPU kernels' order (row 0, then component 0, 1, ...), so results match the CPU.
// Options (CudaReconstructorOptions) select the work mapping, the load cache policy, the row
// batches, the CTA size and whether successive frames alternate the traversal direction (the
// tail of one frame, still in L2, starts the next).
#include "CudaCheck.h"
#include "eigenpack/cuda/CudaReconstructor.h"

#include <cuda_fp16.h>
#include <string>
#include <type_traits>
#include <vector>

namespace eigenpack {

using cuda::check;
using cuda::DeviceBuffer;

namespace {

constexpr int kValuesPerThread = 8;

// One basis row's 8 values of this thread, raw, so eight rows in flight cost 32 registers (fp16).
template <typename Basis> struct RawRow;
template <> struct RawRow<__half> { uint4 a; };
template <> struct RawRow<float> { float4 a, b; };

template <bool Streaming, class Chunk> // uint4 (8 halves) or float4
__device__ inline Chunk loadChunk(const Chunk* p) {
    if constexpr (Streaming)
        return __ldcs(p);
    else
        return __ldg(p);
}

template <bool Streaming> __device__ inline RawRow<__half> loadRow(const __half* p) {
    return {loadChunk<Streaming>(reinterpret_cast<const uint4*>(p))};
}
template <bool Streaming> __device__ inline RawRow<float> loadRow(const float* p) {
    const float4* q = reinterpret_cast<const float4*>(p);
    return {loadChunk<Streaming>(q), loadChunk<Streaming>(q + 1)};
}

__device__ inline void unpack(const RawRow<__half>& r, float x[8]) {
    const uint32_t w[4] = {r.a.x, r.a.y, r.a.z, r.a.w};
#pragma unroll
    for (int i = 0; i < 4; ++i) {
        const float2 f = __half22float2(*reinterpret_cast<const __half2*>(&w[i]));
        x[2 * i] = f.x;
        x[2 * i + 1] = f.y;
    }
}
__device__ inline void unpack(const RawRow<float>& r, float x[8]) {
    x[0] = r.a.x, x[1] = r.a.y, x[2] = r.a.z, x[3] = r.a.w;
    x[4] = r.b.x, x[5] = r.b.y, x[6] = r.b.z, x[7] = r.b.w;
}

__device__ inline unsigned char toUnorm8(float v) {
    v = v > 0.0f ? v : 0.0f; // NaN -> 0
    v = v < 1.0f ? v : 1.0f;
    return (unsigned char)(int)(v * 255.0f + 0.5f);
}
__device__ inline void storeOne(float* out, size_t at, float v) {
    out[at] = v;
}
__device__ inline void storeOne(unsigned char* out, size_t at, float v) {
    out[at] = toUnorm8(v);
}
__device__ inline void storePixel(float* out, size_t at, const float* v) {
    *reinterpret_cast<float4*>(out + at) = make_float4(v[0], v[1], v[2], v[3]);
}
__device__ inline void storePixel(unsigned char* out, size_t at, const float* v) {
    *reinterpret_cast<uchar4*>(out + at) =
        make_uchar4(toUnorm8(v[0]), toUnorm8(v[1]), toUnorm8(v[2]), toUnorm8(v[3]));
}

// Which block and which of its tiles a work item belongs to. Two mappings (CudaWorkMapping):
//  - TileTable: tiles[t] = {block index, tile index within the block}, read per thread pair
//    (8 bytes a tile: ~1.8 % on top of the basis for 10 px cells);
//  - CtaSearch: the CTA's first block comes from a per-CTA table, the CTA loads the blocks'
//    first-tile offsets it can touch into shared memory and each thread binary-searches them
//    (no per-tile bytes; firstTile is a few KB, hot in L2).
// Empty blocks have work items too (their tiles write zeros), so a covering pack needs no clear.
struct WorkTables {
    const uint2* tiles;            // TileTable
    const uint32_t* firstTile;     // CtaSearch: blockCount + 1 prefix sums of tiles per block
    const uint32_t* ctaFirstBlock; // CtaSearch: block holding the CTA's first tile
    uint32_t blockCount;
};

// Row loads (CudaRowLoads): Batch rows' loads are issued before their FMAs. Predicated: rows past
// k are not loaded and add nothing; otherwise the last batch is full, rows past k repeating row
// k (an L1/L2 hit) with score 0.
template <typename Basis, typename Out, bool Streaming, bool Search, int Threads, int Batch, bool Predicated>
__global__ void __launch_bounds__(Threads)
    reconstructKernel(const Basis* __restrict__ basis, const uint32_t* __restrict__ blocks, WorkTables work,
                      uint32_t items, bool reverse, const float* __restrict__ scores, Out* __restrict__ out,
                      int width) {
    constexpr int kTilesPerCta = Threads * kValuesPerThread / kTileWidth;
    const uint32_t cta = reverse ? gridDim.x - 1 - blockIdx.x : blockIdx.x;
    const uint32_t item = cta * uint32_t(Threads) + threadIdx.x;
    uint2 tile; // {block, tile within the block}
    if constexpr (Search) {
        __shared__ uint32_t first[kTilesPerCta + 1];
        const uint32_t lo = __ldg(work.ctaFirstBlock + cta);
        const uint32_t count = min(uint32_t(kTilesPerCta) + 1, work.blockCount + 1 - lo);
        for (uint32_t i = threadIdx.x; i < count; i += Threads)
            first[i] = __ldg(work.firstTile + lo + i);
        __syncthreads();
        if (item >= items) return;
        // Every block has at least one tile, so the item's block is among the next kTilesPerCta.
        const uint32_t t = item >> 1;
        uint32_t a = 0, b = count - 1; // first[a] <= t < first[b]
        while (b - a > 1) {
            const uint32_t m = (a + b) >> 1;
            if (first[m] <= t)
                a = m;
            else
                b = m;
        }
        tile = make_uint2(lo + a, t - first[a]);
    } else {
        if (item >= items) return;
        tile = __ldg(work.tiles + (item >> 1));
    }
    const uint32_t* d = blocks + size_t(tile.x) * 6;
    const uint32_t basisOffset = __ldg(d), scoreOffset = __ldg(d + 1), w2 = __ldg(d + 2), w3 = __ldg(d + 3),
                   w4 = __ldg(d + 4), w5 = __ldg(d + 5);
    const int k = int(w2 & 0xffffu);
    const int bx = int(w3 & 0xffffu), by = int(w3 >> 16), w = int(w4 & 0xffffu), h = int(w4 >> 16);
    const int fc = int(w5 & 0xffu), cc = int((w5 >> 8) & 0xffu);
    const bool empty = ((w5 >> 16) & 0xffu) != 0;
    const int n = w * h * cc;
    const int first =
        int(tile.y) * kTileWidth + int(item & 1u) * kValuesPerThread; // value index in the block
    float v[kValuesPerThread] = {0, 0, 0, 0, 0, 0, 0, 0};
    if (!empty) {
        const Basis* b = basis + basisOffset + size_t(tile.y) * size_t(k + 1) * kTileWidth +
                         (item & 1u) * kValuesPerThread;
        const float* s = scores + scoreOffset;
        unpack(loadRow<Streaming>(b), v);
        for (int j = 0; j < k; j += Batch) {
            RawRow<Basis> raw[Batch];
#pragma unroll
            for (int u = 0; u < Batch; ++u) {
                if constexpr (Predicated) {
                    if (j + u < k) raw[u] = loadRow<Streaming>(b + (j + u + 1) * kTileWidth);
                } else {
                    raw[u] = loadRow<Streaming>(b + min(j + u + 1, k) * kTileWidth);
                }
            }
#pragma unroll
            for (int u = 0; u < Batch; ++u) {
                if (Predicated && j + u >= k) break;
                const float sj = j + u < k ? __ldg(s + j + u) : 0.0f;
                float x[8];
                unpack(raw[u], x);
#pragma unroll
                for (int m = 0; m < kValuesPerThread; ++m)
                    v[m] = fmaf(x[m], sj, v[m]);
            }
        }
    }
    if (cc == 4) { // 8 values = 2 whole pixels (first is a multiple of 8)
#pragma unroll
        for (int q = 0; q < 2; ++q) {
            if (first + 4 * q + 3 >= n) break;
            const int p = (first >> 2) + q;
            storePixel(out, (size_t(by + p / w) * size_t(width) + size_t(bx + p % w)) * 4, v + 4 * q);
        }
    } else {
        for (int m = 0; m < kValuesPerThread && first + m < n; ++m) {
            const int c = (first + m) % cc, p = (first + m) / cc;
            storeOne(out, (size_t(by + p / w) * size_t(width) + size_t(bx + p % w)) * 4 + size_t(fc + c),
                     v[m]);
        }
    }
}

__global__ void readKernel(const uint4* __restrict__ p, size_t n, unsigned int* sink) {
    unsigned int acc = 0;
    for (size_t i = blockIdx.x * size_t(blockDim.x) + threadIdx.x; i < n;
         i += size_t(gridDim.x) * blockDim.x) {
        const uint4 v = __ldg(p + i);
        acc ^= v.x ^ v.y ^ v.z ^ v.w;
    }
    if (acc == 0x9e3779b9u) *sink = acc; // keeps the loads; practically never taken
}

// Run-time options to template arguments.
template <class F> void withBool(bool b, F&& f) {
    if (b)
        f(std::true_type{});
    else
        f(std::false_type{});
}
template <class F> void withRowLoads(CudaRowLoads loads, F&& f) {
    switch (loads) {
    case CudaRowLoads::Full8:
        return f(std::integral_constant<int, 8>{}, std::false_type{});
    case CudaRowLoads::Predicated8:
        return f(std::integral_constant<int, 8>{}, std::true_type{});
    case CudaRowLoads::Full16:
        return f(std::integral_constant<int, 16>{}, std::false_type{});
    case CudaRowLoads::Predicated16:
        return f(std::integral_constant<int, 16>{}, std::true_type{});
    }
}

} // namespace

bool cudaAvailable() {
    int count = 0;
    return cudaGetDeviceCount(&count) == cudaSuccess && count > 0;
}

struct CudaReconstructor::State {
    const RuntimePack* pack = nullptr;
    CudaReconstructorOptions options;
    DeviceBuffer<uint16_t> basis16;
    DeviceBuffer<float> basis32;
    DeviceBuffer<uint32_t> blocks;
    DeviceBuffer<uint2> tiles;            // TileTable
    DeviceBuffer<uint32_t> firstTile;     // CtaSearch
    DeviceBuffer<uint32_t> ctaFirstBlock; // CtaSearch
    WorkTables work{};
    uint32_t items = 0; // two per tile
    DeviceBuffer<float> scores;
    DeviceBuffer<float> outFloat;
    DeviceBuffer<unsigned char> outRgba8;
    uint64_t frame = 0;
    cudaStream_t stream = nullptr;
    cudaEvent_t start = nullptr, stop = nullptr;

    ~State() {
        if (start) cudaEventDestroy(start);
        if (stop) cudaEventDestroy(stop);
        if (stream) cudaStreamDestroy(stream);
    }

    template <typename Basis, typename Out>
    void run(const Basis* basis, const float* s, Out* out, bool reverse) {
        withBool(options.streamingLoads, [&](auto streaming) {
            withBool(options.mapping == CudaWorkMapping::CtaSearch, [&](auto search) {
                withBool(options.threadsPerCta == 128, [&](auto small) {
                    withRowLoads(options.rowLoads, [&](auto batch, auto predicated) {
                        constexpr int threads = decltype(small)::value ? 128 : 256;
                        const dim3 grid((items + threads - 1) / threads);
                        reconstructKernel<Basis, Out, decltype(streaming)::value, decltype(search)::value,
                                          threads, decltype(batch)::value, decltype(predicated)::value>
                            <<<grid, threads, 0, stream>>>(basis, blocks.ptr, work, items, reverse, s, out,
                                                           pack->imageWidth);
                    });
                });
            });
        });
    }

    void launch(int view, OutputFormat format) {
        const RuntimePack& p = *pack;
        const size_t values = size_t(p.imageWidth) * size_t(p.imageHeight) * 4;
        if (!p.coversImage) {
            if (format == OutputFormat::Float32)
                check(cudaMemsetAsync(outFloat.ptr, 0, values * 4, stream), "cudaMemsetAsync");
            else
                check(cudaMemsetAsync(outRgba8.ptr, 0, values, stream), "cudaMemsetAsync");
        }
        if (items == 0) return;
        const float* s = scores.ptr + size_t(view) * p.scoresPerView;
        const bool reverse = options.alternateOrder && (frame++ & 1u) != 0;
        const __half* b16 = reinterpret_cast<const __half*>(basis16.ptr);
        const bool half = p.storage == StorageType::Float16;
        if (format == OutputFormat::Float32) {
            if (half)
                run(b16, s, outFloat.ptr, reverse);
            else
                run(basis32.ptr, s, outFloat.ptr, reverse);
        } else {
            if (half)
                run(b16, s, outRgba8.ptr, reverse);
            else
                run(basis32.ptr, s, outRgba8.ptr, reverse);
        }
        check(cudaGetLastError(), "reconstruct kernel launch");
    }
};

CudaReconstructor::CudaReconstructor(const RuntimePack& pack, const CudaReconstructorOptions& options)
    : ReconstructionBackend(pack.imageWidth, pack.imageHeight), mState(std::make_unique<State>()) {
    State& s = *mState;
    s.pack = &pack;
    s.options = options;
    if (options.threadsPerCta != 128 && options.threadsPerCta != 256)
        throw Error("cuda: threadsPerCta must be 128 or 256, not " + std::to_string(options.threadsPerCta));
    if (int(options.rowLoads) < 0 || int(options.rowLoads) > int(CudaRowLoads::Predicated16))
        throw Error("cuda: unknown rowLoads " + std::to_string(int(options.rowLoads)));
    if (!cudaAvailable()) throw Error("cuda: no CUDA device");
    check(cudaStreamCreate(&s.stream), "cudaStreamCreate");
    check(cudaEventCreate(&s.start), "cudaEventCreate");
    check(cudaEventCreate(&s.stop), "cudaEventCreate");
    if (pack.storage == StorageType::Float16) {
        s.basis16 = DeviceBuffer<uint16_t>(pack.basis16.size());
        s.basis16.upload(pack.basis16.data(), pack.basis16.size());
    } else {
        s.basis32 = DeviceBuffer<float>(pack.basis32.size());
        s.basis32.upload(pack.basis32.data(), pack.basis32.size());
    }
    static_assert(sizeof(RuntimeBlock) == 24);
    s.blocks = DeviceBuffer<uint32_t>(pack.blocks.size() * 6);
    s.blocks.upload(reinterpret_cast<const uint32_t*>(pack.blocks.data()), pack.blocks.size() * 6);
    // The flat work list: every tile of every block, in basis order (Empty blocks included: they
    // write zeros; they store no tiles but need ceil(values / 16) items).
    std::vector<uint32_t> firstTile(pack.blocks.size() + 1, 0);
    for (size_t b = 0; b < pack.blocks.size(); ++b)
        firstTile[b + 1] =
            firstTile[b] + uint32_t((pack.blocks[b].valueCount() + kTileWidth - 1) / kTileWidth);
    const size_t tileCount = firstTile.back();
    if (tileCount * 2 > size_t(UINT32_MAX) - 256) throw Error("cuda: pack has too many tiles for one launch");
    s.items = uint32_t(tileCount * 2);
    s.work.blockCount = uint32_t(pack.blocks.size());
    if (options.mapping == CudaWorkMapping::TileTable) {
        std::vector<uint2> tiles;
        tiles.reserve(tileCount);
        for (size_t b = 0; b < pack.blocks.size(); ++b)
            for (uint32_t t = 0; t < firstTile[b + 1] - firstTile[b]; ++t)
                tiles.push_back(make_uint2(uint32_t(b), t));
        s.tiles = DeviceBuffer<uint2>(tiles.size());
        s.tiles.upload(tiles.data(), tiles.size());
        s.work.tiles = s.tiles.ptr;
    } else {
        const uint32_t threads = uint32_t(options.threadsPerCta);
        const uint32_t ctas = (s.items + threads - 1) / threads;
        std::vector<uint32_t> ctaFirst(ctas);
        uint32_t b = 0;
        for (uint32_t c = 0; c < ctas; ++c) {
            const uint32_t t = c * threads * kValuesPerThread / kTileWidth;
            while (firstTile[b + 1] <= t)
                ++b;
            ctaFirst[c] = b;
        }
        s.firstTile = DeviceBuffer<uint32_t>(firstTile.size());
        s.firstTile.upload(firstTile.data(), firstTile.size());
        s.ctaFirstBlock = DeviceBuffer<uint32_t>(ctaFirst.size());
        s.ctaFirstBlock.upload(ctaFirst.data(), ctaFirst.size());
        s.work.firstTile = s.firstTile.ptr;
        s.work.ctaFirstBlock = s.ctaFirstBlock.ptr;
    }
    s.scores = DeviceBuffer<float>(pack.scores.size());
    s.scores.upload(pack.scores.data(), pack.scores.size());
    const size_t values = size_t(pack.imageWidth) * size_t(pack.imageHeight) * 4;
    s.outFloat = DeviceBuffer<float>(values);
    s.outRgba8 = DeviceBuffer<unsigned char>(values);
}

CudaReconstructor::~CudaReconstructor() = default;

std::string CudaReconstructor::deviceName() const {
    return cudaDeviceName();
}

std::string cudaDeviceName() {
    int device = 0;
    cudaDeviceProp prop{};
    if (cudaGetDevice(&device) != cudaSuccess || cudaGetDeviceProperties(&prop, device) != cudaSuccess)
        return "?";
    return prop.name;
}

void CudaReconstructor::reconstruct(int view, float* out) {
    checkView(*mState->pack, view);
    mState->launch(view, OutputFormat::Float32);
    check(cudaMemcpyAsync(out, mState->outFloat.ptr, mState->outFloat.count * 4, cudaMemcpyDeviceToHost,
                          mState->stream),
          "cudaMemcpyAsync");
    check(cudaStreamSynchronize(mState->stream), "cudaStreamSynchronize");
}

void CudaReconstructor::reconstructRgba8(int view, uint8_t* out) {
    checkView(*mState->pack, view);
    mState->launch(view, OutputFormat::Rgba8);
    check(cudaMemcpyAsync(out, mState->outRgba8.ptr, mState->outRgba8.count, cudaMemcpyDeviceToHost,
                          mState->stream),
          "cudaMemcpyAsync");
    check(cudaStreamSynchronize(mState->stream), "cudaStreamSynchronize");
}

double CudaReconstructor::timeFrames(int firstView, int frames, OutputFormat format) {
    checkView(*mState->pack, firstView);
    State& s = *mState;
    check(cudaEventRecord(s.start, s.stream), "cudaEventRecord");
    for (int f = 0; f < frames; ++f)
        s.launch((firstView + f) % s.pack->viewCount, format);
    check(cudaEventRecord(s.stop, s.stream), "cudaEventRecord");
    check(cudaEventSynchronize(s.stop), "cudaEventSynchronize");
    float ms = 0;
    check(cudaEventElapsedTime(&ms, s.start, s.stop), "cudaEventElapsedTime");
    return double(ms) * 1e-3;
}

double cudaReadBandwidth(size_t bytes, int repeats) {
    const size_t n = bytes / 16;
    DeviceBuffer<uint4> buffer(n);
    DeviceBuffer<unsigned int> sink(1);
    check(cudaMemset(buffer.ptr, 1, n * 16), "cudaMemset");
    int device = 0, sms = 0;
    check(cudaGetDevice(&device), "cudaGetDevice");
    check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device), "cudaDeviceGetAttribute");
    cudaEvent_t a, b;
    check(cudaEventCreate(&a), "cudaEventCreate");
    check(cudaEventCreate(&b), "cudaEventCreate");
    double best = 0;
    for (int r = 0; r < repeats + 1; ++r) {
        check(cudaEventRecord(a), "cudaEventRecord");
        readKernel<<<unsigned(sms * 8), 512>>>(buffer.ptr, n, sink.ptr);
        check(cudaEventRecord(b), "cudaEventRecord");
        check(cudaEventSynchronize(b), "cudaEventSynchronize");
        float ms = 0;
        check(cudaEventElapsedTime(&ms, a, b), "cudaEventElapsedTime");
        if (r > 0) best = std::max(best, double(n * 16) / (double(ms) * 1e-3));
    }
    cudaEventDestroy(a);
    cudaEventDestroy(b);
    return best;
}

} // namespace eigenpack
