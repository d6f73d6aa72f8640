// Gathering a band's blocks on the device (CudaBakeKernels.h).
#include "CudaBakeKernels.h"
#include "CudaCheck.h"

namespace eigenpack::detail {

namespace {

constexpr int kThreads = 128;

// One CUDA block per (block, view): its values into out, its partial sums into partial.
__global__ void gatherKernel(const float* __restrict__ band, int views, int width, int rows,
                             const GatherBlock* __restrict__ blocks, int values, int dropAlpha,
                             float transparentAlpha, float* __restrict__ out, int* opaque, int* nonFinite,
                             double* partial) {
    const int b = int(blockIdx.x), v = int(blockIdx.y);
    const GatherBlock g = blocks[b];
    const float* view = band + size_t(v) * size_t(rows) * size_t(width) * 4;
    float* dst = out + (size_t(b) * size_t(views) + size_t(v)) * size_t(values);
    const bool zeroAlpha = dropAlpha && g.firstChannel + g.channelCount == 4;
    double sum = 0;
    int bad = 0, seen = 0;
    for (int i = int(threadIdx.x); i < values; i += kThreads) {
        const int c = i % g.channelCount, p = i / g.channelCount;
        const int x = g.x + p % g.width, y = g.y + p / g.width;
        const float* px = view + (size_t(y) * size_t(width) + size_t(x)) * 4;
        float value = px[g.firstChannel + c];
        if (!isfinite(value)) ++bad;
        if (zeroAlpha && g.firstChannel + c == 3) value = 0.0f;
        dst[i] = value;
        sum += double(value) * double(value);
        if (c == 0) { // each pixel's alpha once
            const float a = px[3];
            if (!isfinite(a)) ++bad;
            if (!(a < transparentAlpha)) seen = 1;
        }
    }
    __shared__ double sums[kThreads];
    __shared__ int bads[kThreads], seens[kThreads];
    sums[threadIdx.x] = sum;
    bads[threadIdx.x] = bad;
    seens[threadIdx.x] = seen;
    __syncthreads();
    for (int step = kThreads / 2; step > 0; step /= 2) {
        if (int(threadIdx.x) < step) {
            sums[threadIdx.x] += sums[threadIdx.x + step];
            bads[threadIdx.x] += bads[threadIdx.x + step];
            seens[threadIdx.x] |= seens[threadIdx.x + step];
        }
        __syncthreads();
    }
    if (threadIdx.x == 0) {
        partial[size_t(b) * size_t(views) + size_t(v)] = sums[0];
        if (bads[0]) atomicAdd(&nonFinite[b], bads[0]);
        if (seens[0]) atomicOr(&opaque[b], 1);
    }
}

// Per block, the partial sums in view order.
__global__ void sumKernel(const double* partial, int views, int count, double* squaredNorm) {
    const int b = int(blockIdx.x) * blockDim.x + int(threadIdx.x);
    if (b >= count) return;
    double s = 0;
    for (int v = 0; v < views; ++v)
        s += partial[size_t(b) * size_t(views) + size_t(v)];
    squaredNorm[b] = s;
}

} // namespace

void gatherBand(const float* band, int views, int width, int rows, const GatherBlock* blocks, int count,
                int values, bool dropAlpha, float transparentAlpha, float* out, int* opaque,
                double* squaredNorm, int* nonFinite, double* partial) {
    if (count < 1) return;
    cuda::check(cudaMemset(opaque, 0, size_t(count) * sizeof(int)), "cudaMemset");
    cuda::check(cudaMemset(nonFinite, 0, size_t(count) * sizeof(int)), "cudaMemset");
    gatherKernel<<<dim3(unsigned(count), unsigned(views), 1), kThreads>>>(
        band, views, width, rows, blocks, values, dropAlpha ? 1 : 0, transparentAlpha, out, opaque, nonFinite,
        partial);
    cuda::check(cudaGetLastError(), "gather kernel");
    sumKernel<<<unsigned((count + 127) / 128), 128>>>(partial, views, count, squaredNorm);
    cuda::check(cudaGetLastError(), "sum kernel");
    cuda::check(cudaDeviceSynchronize(), "gather kernel");
}

} // namespace eigenpack::detail
