// CUDA reconstruction of a RuntimePack view: x = row0 + sum_j s_j * row_{j+1} per tile value.
// Memory bound: each thread reads one 8-byte (fp16) or 16-byte (fp32) chunk per basis row; a
// warp covers 8 tiles, i.e. 8 full 32-byte sectors per row, so every byte fetched is used.
#include "eigenpack/CudaReconstructor.h"

#include "CudaCheck.h"

#include <cuda_fp16.h>

#include <string>

namespace eigenpack {

using cuda::check;
using cuda::DeviceBuffer;

namespace {

constexpr int kThreads = 128;

__device__ inline void load4(const __half* p, float v[4]) {
    const uint2 raw = __ldg(reinterpret_cast<const uint2*>(p));
    const float2 a = __half22float2(*reinterpret_cast<const __half2*>(&raw.x));
    const float2 b = __half22float2(*reinterpret_cast<const __half2*>(&raw.y));
    v[0] = a.x;
    v[1] = a.y;
    v[2] = b.x;
    v[3] = b.y;
}
__device__ inline void load4(const float* p, float v[4]) {
    const float4 a = __ldg(reinterpret_cast<const float4*>(p));
    v[0] = a.x;
    v[1] = a.y;
    v[2] = a.z;
    v[3] = a.w;
}

__device__ inline unsigned char toUnorm8(float v) {
    v = v > 0.0f ? v : 0.0f; // NaN -> 0
    v = v < 1.0f ? v : 1.0f;
    return (unsigned char)(int)(v * 255.0f + 0.5f);
}
__device__ inline void storeOne(float* out, size_t at, float v) { out[at] = v; }
__device__ inline void storeOne(unsigned char* out, size_t at, float v) { out[at] = toUnorm8(v); }
__device__ inline void storePixel(float* out, size_t at, const float v[4]) {
    *reinterpret_cast<float4*>(out + at) = make_float4(v[0], v[1], v[2], v[3]);
}
__device__ inline void storePixel(unsigned char* out, size_t at, const float v[4]) {
    *reinterpret_cast<uchar4*>(out + at) = make_uchar4(toUnorm8(v[0]), toUnorm8(v[1]), toUnorm8(v[2]), toUnorm8(v[3]));
}

// One thread block per pack block; block words as documented in RuntimePack.h.
template <typename Basis, typename Out>
__global__ void __launch_bounds__(kThreads) reconstructKernel(const Basis* __restrict__ basis,
                                                              const uint32_t* __restrict__ blocks,
                                                              const float* __restrict__ scores, Out* __restrict__ out,
                                                              int width) {
    const uint32_t* d = blocks + size_t(blockIdx.x) * 6;
    const uint32_t basisOffset = __ldg(d), scoreOffset = __ldg(d + 1), w2 = __ldg(d + 2), w3 = __ldg(d + 3),
                   w4 = __ldg(d + 4), w5 = __ldg(d + 5);
    const int k = int(w2 & 0xffffu);
    const int bx = int(w3 & 0xffffu), by = int(w3 >> 16), w = int(w4 & 0xffffu), h = int(w4 >> 16);
    const int fc = int(w5 & 0xffu), cc = int((w5 >> 8) & 0xffu);
    const bool empty = ((w5 >> 16) & 0xffu) != 0;
    const int n = w * h * cc;
    const float* s = scores + scoreOffset;
    const int rowStride = 16;
    for (int i = threadIdx.x * 4; i < n; i += kThreads * 4) {
        float v[4] = {0.0f, 0.0f, 0.0f, 0.0f};
        if (!empty) {
            const Basis* b = basis + basisOffset + size_t(i >> 4) * size_t(k + 1) * 16 + (i & 15);
            load4(b, v);
            int j = 0;
            // Eight rows' loads in flight before their FMAs (memory-level parallelism).
            for (; j + 8 <= k; j += 8) {
                float x[8][4];
#pragma unroll
                for (int u = 0; u < 8; ++u) load4(b + (j + u + 1) * rowStride, x[u]);
#pragma unroll
                for (int u = 0; u < 8; ++u) {
                    const float sj = __ldg(s + j + u);
#pragma unroll
                    for (int m = 0; m < 4; ++m) v[m] = fmaf(x[u][m], sj, v[m]);
                }
            }
            for (; j < k; ++j) {
                float x[4];
                load4(b + (j + 1) * rowStride, x);
                const float sj = __ldg(s + j);
#pragma unroll
                for (int m = 0; m < 4; ++m) v[m] = fmaf(x[m], sj, v[m]);
            }
        }
        if (cc == 4 && i + 3 < n) { // values i..i+3 are one pixel's RGBA
            const int p = i >> 2;
            storePixel(out, (size_t(by + p / w) * size_t(width) + size_t(bx + p % w)) * 4, v);
        } else {
            for (int m = 0; m < 4 && i + m < n; ++m) {
                const int c = (i + m) % cc, p = (i + m) / cc;
                storeOne(out, (size_t(by + p / w) * size_t(width) + size_t(bx + p % w)) * 4 + size_t(fc + c), v[m]);
            }
        }
    }
}

__global__ void readKernel(const uint4* __restrict__ p, size_t n, unsigned int* sink) {
    unsigned int acc = 0;
    for (size_t i = blockIdx.x * size_t(blockDim.x) + threadIdx.x; i < n; i += size_t(gridDim.x) * blockDim.x) {
        const uint4 v = __ldg(p + i);
        acc ^= v.x ^ v.y ^ v.z ^ v.w;
    }
    if (acc == 0x9e3779b9u) *sink = acc; // keeps the loads; practically never taken
}

} // namespace

bool cudaAvailable() {
    int count = 0;
    return cudaGetDeviceCount(&count) == cudaSuccess && count > 0;
}

struct CudaReconstructor::State {
    const RuntimePack* pack = nullptr;
    DeviceBuffer<uint16_t> basis16;
    DeviceBuffer<float> basis32;
    DeviceBuffer<uint32_t> blocks;
    DeviceBuffer<float> scores;
    DeviceBuffer<float> outFloat;
    DeviceBuffer<unsigned char> outRgba8;
    cudaStream_t stream = nullptr;
    cudaEvent_t start = nullptr, stop = nullptr;

    ~State() {
        if (start) cudaEventDestroy(start);
        if (stop) cudaEventDestroy(stop);
        if (stream) cudaStreamDestroy(stream);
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
        if (p.blocks.empty()) return;
        const float* s = scores.ptr + size_t(view) * p.scoresPerView;
        const dim3 grid(unsigned(p.blocks.size()));
        const bool half = p.storage == StorageType::Float16;
        const __half* b16 = reinterpret_cast<const __half*>(basis16.ptr);
        if (format == OutputFormat::Float32) {
            if (half)
                reconstructKernel<<<grid, kThreads, 0, stream>>>(b16, blocks.ptr, s, outFloat.ptr, p.imageWidth);
            else
                reconstructKernel<<<grid, kThreads, 0, stream>>>(basis32.ptr, blocks.ptr, s, outFloat.ptr, p.imageWidth);
        } else {
            if (half)
                reconstructKernel<<<grid, kThreads, 0, stream>>>(b16, blocks.ptr, s, outRgba8.ptr, p.imageWidth);
            else
                reconstructKernel<<<grid, kThreads, 0, stream>>>(basis32.ptr, blocks.ptr, s, outRgba8.ptr, p.imageWidth);
        }
        check(cudaGetLastError(), "reconstruct kernel launch");
    }
};

CudaReconstructor::CudaReconstructor(const RuntimePack& pack)
    : ReconstructionBackend(pack.imageWidth, pack.imageHeight), mState(std::make_unique<State>()) {
    State& s = *mState;
    s.pack = &pack;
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
    s.scores = DeviceBuffer<float>(pack.scores.size());
    s.scores.upload(pack.scores.data(), pack.scores.size());
    const size_t values = size_t(pack.imageWidth) * size_t(pack.imageHeight) * 4;
    s.outFloat = DeviceBuffer<float>(values);
    s.outRgba8 = DeviceBuffer<unsigned char>(values);
}

CudaReconstructor::~CudaReconstructor() = default;

std::string CudaReconstructor::deviceName() const {
    int device = 0;
    cudaDeviceProp prop{};
    if (cudaGetDevice(&device) != cudaSuccess || cudaGetDeviceProperties(&prop, device) != cudaSuccess) return "?";
    return prop.name;
}

void CudaReconstructor::reconstruct(int view, float* out) {
    checkView(*mState->pack, view);
    mState->launch(view, OutputFormat::Float32);
    check(cudaMemcpyAsync(out, mState->outFloat.ptr, mState->outFloat.count * 4, cudaMemcpyDeviceToHost, mState->stream),
          "cudaMemcpyAsync");
    check(cudaStreamSynchronize(mState->stream), "cudaStreamSynchronize");
}

void CudaReconstructor::reconstructRgba8(int view, uint8_t* out) {
    checkView(*mState->pack, view);
    mState->launch(view, OutputFormat::Rgba8);
    check(cudaMemcpyAsync(out, mState->outRgba8.ptr, mState->outRgba8.count, cudaMemcpyDeviceToHost, mState->stream),
          "cudaMemcpyAsync");
    check(cudaStreamSynchronize(mState->stream), "cudaStreamSynchronize");
}

double CudaReconstructor::timeFrames(int firstView, int frames, OutputFormat format) {
    checkView(*mState->pack, firstView);
    State& s = *mState;
    check(cudaEventRecord(s.start, s.stream), "cudaEventRecord");
    for (int f = 0; f < frames; ++f) s.launch((firstView + f) % s.pack->viewCount, format);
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
