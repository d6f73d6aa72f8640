// Batched top-k PCA on the GPU (see CudaPca.h). Per block the data is the column-major
// values x views matrix A (= the row-major views x values block), centred in place; the
// values-side Gram G = A A^T; subspace iteration Q <- orth(G Q) with Cholesky-QR2 in double;
// Rayleigh-Ritz T = Q^T G Q, eig(T) = W diag(theta) W^T (on the host, RitzHost.h); basis Q W,
// scores A^T Q W.
#include "CudaCheck.h"
#include "RitzHost.h"
#include "eigenpack/cuda/CudaPca.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cublas_v2.h>
#include <string>

namespace eigenpack {

using cuda::check;
using cuda::checkCode;
using cuda::DeviceBuffer;

namespace {

constexpr int kMaxBlock = kGpuPcaMaxBlock;

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// Mean over views, centring in place, and the total scatter (double, fixed reduction order).
__global__ void centreKernel(float* a, float* mean, double* total, int views, int values) {
    float* block = a + size_t(blockIdx.x) * size_t(views) * size_t(values);
    double energy = 0;
    for (int i = threadIdx.x; i < values; i += blockDim.x) {
        double sum = 0;
        for (int v = 0; v < views; ++v)
            sum += block[size_t(v) * values + i];
        const float m = float(sum / views);
        mean[size_t(blockIdx.x) * values + i] = m;
        for (int v = 0; v < views; ++v) {
            const float x = block[size_t(v) * values + i] - m;
            block[size_t(v) * values + i] = x;
            energy += double(x) * x;
        }
    }
    __shared__ double partial[256];
    partial[threadIdx.x] = energy;
    __syncthreads();
    for (int step = blockDim.x / 2; step > 0; step /= 2) {
        if (int(threadIdx.x) < step) partial[threadIdx.x] += partial[threadIdx.x + step];
        __syncthreads();
    }
    if (threadIdx.x == 0) total[blockIdx.x] = partial[0];
}

// A fixed pseudo-random start block (splitmix-style hash), so results are reproducible.
__global__ void startKernel(float* q, size_t n) {
    for (size_t i = blockIdx.x * size_t(blockDim.x) + threadIdx.x; i < n;
         i += size_t(gridDim.x) * blockDim.x) {
        unsigned long long z = (i + 1) * 0x9e3779b97f4a7c15ull;
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        z ^= z >> 31;
        q[i] = float(double(z >> 11) * 0x1.0p-53 * 2.0 - 1.0);
    }
}

// Cholesky-QR2 of each block's values x b column-major Y, in place: M = Y^T Y in double,
// M + shift I = R^T R, Y <- Y R^-1; twice (the second pass restores orthogonality lost to
// cond(Y)^2 in the first). Columns that are numerically zero stay (near) zero.
__global__ void cholQr2Kernel(float* y, int values, int b) {
    __shared__ double m[kMaxBlock][kMaxBlock + 1];
    float* block = y + size_t(blockIdx.x) * size_t(values) * size_t(b);
    const int tid = threadIdx.x;
    const int threads = blockDim.x;
    for (int pass = 0; pass < 2; ++pass) {
        for (int p = tid; p < b * b; p += threads) {
            const int i = p / b, j = p % b;
            if (j < i) continue;
            double sum = 0;
            for (int r = 0; r < values; ++r)
                sum += double(block[r + size_t(i) * values]) * block[r + size_t(j) * values];
            m[i][j] = sum;
        }
        __syncthreads();
        if (tid == 0) {
            double trace = 0;
            for (int c = 0; c < b; ++c)
                trace += m[c][c];
            const double shift = 1e-13 * trace + 1e-300;
            // Upper Cholesky factor in place: m[c][c..] = row c of R.
            for (int c = 0; c < b; ++c) {
                double d = m[c][c] + shift;
                for (int l = 0; l < c; ++l)
                    d -= m[l][c] * m[l][c];
                d = d > shift ? sqrt(d) : sqrt(shift);
                m[c][c] = d;
                for (int col = c + 1; col < b; ++col) {
                    double e = m[c][col];
                    for (int l = 0; l < c; ++l)
                        e -= m[l][c] * m[l][col];
                    m[c][col] = e / d;
                }
            }
        }
        __syncthreads();
        for (int r = tid; r < values; r += threads) {
            double q[kMaxBlock];
            for (int c = 0; c < b; ++c) {
                double e = block[r + size_t(c) * values];
                for (int l = 0; l < c; ++l)
                    e -= q[l] * m[l][c];
                q[c] = e / m[c][c];
            }
            for (int c = 0; c < b; ++c)
                block[r + size_t(c) * values] = float(q[c]);
        }
        __syncthreads();
    }
}

// Per block, per kept Ritz pair (columns b-1 .. b-k of v, eigenvalues ascending in w):
// |G v - theta v|; the block's maximum relative to its largest theta goes to out.
__global__ void residualKernel(const float* gv, const float* v, const float* w, float* out, int values, int b,
                               int k) {
    const size_t base = size_t(blockIdx.x) * size_t(values) * size_t(b);
    const float* theta = w + size_t(blockIdx.x) * b;
    __shared__ float worst;
    if (threadIdx.x == 0) worst = 0;
    __syncthreads();
    for (int c = b - k + int(threadIdx.x); c < b; c += blockDim.x) {
        double sum = 0;
        for (int r = 0; r < values; ++r) {
            const double d = double(gv[base + r + size_t(c) * values]) -
                             double(theta[c]) * v[base + r + size_t(c) * values];
            sum += d * d;
        }
        atomicMax(reinterpret_cast<int*>(&worst),
                  __float_as_int(float(sqrt(sum)))); // non-negative floats order as ints
    }
    __syncthreads();
    if (threadIdx.x == 0) out[blockIdx.x] = theta[b - 1] > 0 ? worst / theta[b - 1] : 0.0f;
}

struct Handles {
    cublasHandle_t blas = nullptr;
    Handles() { checkCode(cublasCreate(&blas), "cublasCreate"); }
    ~Handles() {
        if (blas) cublasDestroy(blas);
    }
    Handles(const Handles&) = delete;
    Handles& operator=(const Handles&) = delete;
};

// C_i = op(A_i) op(B_i), column-major, for every block i.
void gemmBatched(cublasHandle_t h, cublasOperation_t ta, cublasOperation_t tb, int m, int n, int k,
                 const float* a, int lda, long long strideA, const float* b, int ldb, long long strideB,
                 float* c, int ldc, long long strideC, int batch) {
    const float one = 1.0f, zero = 0.0f;
    checkCode(cublasSgemmStridedBatched(h, ta, tb, m, n, k, &one, a, lda, strideA, b, ldb, strideB, &zero, c,
                                        ldc, strideC, batch),
              "cublasSgemmStridedBatched");
}

void validate(int blocks, int views, int values, const GpuPcaSettings& s) {
    const int b = s.k + s.guard;
    if (blocks < 1 || views < 2 || values < 1)
        throw Error("gpu pca: need at least one block, two views and one value");
    if (s.k < 1 || s.guard < 0 || b > kMaxBlock || b > values || s.iterations < 1)
        throw Error("gpu pca: need 1 <= k, k + guard <= min(" + std::to_string(kMaxBlock) +
                    ", values) and at least one iteration, got k " + std::to_string(s.k) + " guard " +
                    std::to_string(s.guard) + " for " + std::to_string(values) + " values");
}

// Adds 0.5 + noise * hash to every value (the synthetic data's mean and full-rank floor).
__global__ void offsetKernel(float* a, size_t n, float noise) {
    for (size_t i = blockIdx.x * size_t(blockDim.x) + threadIdx.x; i < n;
         i += size_t(gridDim.x) * blockDim.x) {
        unsigned long long z = (i + 7) * 0xd1b54a32d192ed03ull;
        z = (z ^ (z >> 29)) * 0xbf58476d1ce4e5b9ull;
        z ^= z >> 32;
        a[i] += 0.5f + noise * float(double(z & 0xffffffu) / double(0x1000000) - 0.5);
    }
}

__global__ void scaleColumnsKernel(float* w, int rows, int cols, size_t n) {
    // w: rows x cols column-major per block (rows = rank); row r scaled by 1 / (1 + r).
    for (size_t i = blockIdx.x * size_t(blockDim.x) + threadIdx.x; i < n; i += size_t(gridDim.x) * blockDim.x)
        w[i] *= 0.2f / float(1 + int(i % size_t(rows)));
    (void)cols;
}

// The pipeline on device data (centred in place, so destroyed).
GpuPcaResult pcaOnDevice(Handles& h, float* a, int blocks, int views, int values, const GpuPcaSettings& s) {
    const int b = s.k + s.guard;
    GpuPcaResult r;
    r.blocks = blocks;
    r.views = views;
    r.values = values;
    r.k = s.k;
    const size_t blockData = size_t(views) * size_t(values);
    auto t = Clock::now();
    DeviceBuffer<float> mean(size_t(blocks) * values);
    DeviceBuffer<double> total{size_t(blocks)};
    centreKernel<<<blocks, 256>>>(a, mean.ptr, total.ptr, views, values);
    check(cudaGetLastError(), "centre kernel");
    const long long gramStride = (long long)values * values, qStride = (long long)values * b;
    DeviceBuffer<float> gram(size_t(blocks) * size_t(gramStride));
    // G = A A^T with A values x views column-major (lda = values).
    gemmBatched(h.blas, CUBLAS_OP_N, CUBLAS_OP_T, values, values, views, a, values, (long long)blockData, a,
                values, (long long)blockData, gram.ptr, values, gramStride, blocks);
    check(cudaDeviceSynchronize(), "cudaDeviceSynchronize");
    r.gramSeconds = since(t);

    t = Clock::now();
    DeviceBuffer<float> q(size_t(blocks) * size_t(qStride)), y(size_t(blocks) * size_t(qStride));
    startKernel<<<1024, 256>>>(q.ptr, q.count);
    const int cholThreads = 256;
    cholQr2Kernel<<<blocks, cholThreads>>>(q.ptr, values, b);
    check(cudaGetLastError(), "cholQr2 kernel");
    for (int it = 0; it < s.iterations; ++it) {
        gemmBatched(h.blas, CUBLAS_OP_N, CUBLAS_OP_N, values, b, values, gram.ptr, values, gramStride, q.ptr,
                    values, qStride, y.ptr, values, qStride, blocks);
        cholQr2Kernel<<<blocks, cholThreads>>>(y.ptr, values, b);
        check(cudaGetLastError(), "cholQr2 kernel");
        std::swap(q, y);
    }
    // Rayleigh-Ritz: y = G q, T = q^T y (b x b), eig(T), v = q W.
    gemmBatched(h.blas, CUBLAS_OP_N, CUBLAS_OP_N, values, b, values, gram.ptr, values, gramStride, q.ptr,
                values, qStride, y.ptr, values, qStride, blocks);
    DeviceBuffer<float> tmat(size_t(blocks) * b * b), w(size_t(blocks) * b);
    gemmBatched(h.blas, CUBLAS_OP_T, CUBLAS_OP_N, b, b, values, q.ptr, values, qStride, y.ptr, values,
                qStride, tmat.ptr, b, (long long)b * b, blocks);
    {
        // The b x b problems are small: solved on the host in double, eigenvectors over T.
        std::vector<float> ht(tmat.count), hw(w.count);
        tmat.download(ht.data(), ht.size());
        detail::ritzOnHost(ht.data(), blocks, b, hw.data());
        tmat.upload(ht.data(), ht.size());
        w.upload(hw.data(), hw.size());
    }
    DeviceBuffer<float> v(size_t(blocks) * size_t(qStride));
    gemmBatched(h.blas, CUBLAS_OP_N, CUBLAS_OP_N, values, b, b, q.ptr, values, qStride, tmat.ptr, b,
                (long long)b * b, v.ptr, values, qStride, blocks);
    // Scores A^T v (views x b) and the residual check G v - theta v.
    DeviceBuffer<float> scores(size_t(blocks) * size_t(views) * b);
    gemmBatched(h.blas, CUBLAS_OP_T, CUBLAS_OP_N, views, b, values, a, values, (long long)blockData, v.ptr,
                values, qStride, scores.ptr, views, (long long)views * b, blocks);
    gemmBatched(h.blas, CUBLAS_OP_N, CUBLAS_OP_N, values, b, values, gram.ptr, values, gramStride, v.ptr,
                values, qStride, y.ptr, values, qStride, blocks);
    DeviceBuffer<float> residual{size_t(blocks)};
    residualKernel<<<blocks, 32>>>(y.ptr, v.ptr, w.ptr, residual.ptr, values, b, s.k);
    check(cudaGetLastError(), "residual kernel");
    check(cudaDeviceSynchronize(), "cudaDeviceSynchronize");
    r.eigenSeconds = since(t);

    t = Clock::now();
    std::vector<float> hv(v.count), hw(w.count), hs(scores.count), hr(residual.count);
    v.download(hv.data(), hv.size());
    w.download(hw.data(), hw.size());
    scores.download(hs.data(), hs.size());
    residual.download(hr.data(), hr.size());
    r.mean.resize(mean.count);
    mean.download(r.mean.data(), r.mean.size());
    r.totalEnergy.resize(total.count);
    total.download(r.totalEnergy.data(), r.totalEnergy.size());
    r.downloadSeconds = since(t);

    // Descending order, and the CPU's sign rule: each basis row's largest-magnitude entry positive.
    r.basis.resize(size_t(blocks) * s.k * values);
    r.eigenvalues.resize(size_t(blocks) * s.k);
    r.scores.resize(size_t(blocks) * views * s.k);
    for (int blk = 0; blk < blocks; ++blk) {
        r.maxRelativeResidual = std::max(r.maxRelativeResidual, double(hr[size_t(blk)]));
        for (int j = 0; j < s.k; ++j) {
            const int c = b - 1 - j;
            const float* col = hv.data() + size_t(blk) * qStride + size_t(c) * values;
            int at = 0;
            for (int i = 1; i < values; ++i)
                if (std::abs(col[i]) > std::abs(col[at])) at = i;
            const float sign = col[at] < 0 ? -1.0f : 1.0f;
            float* row = r.basis.data() + (size_t(blk) * s.k + j) * values;
            for (int i = 0; i < values; ++i)
                row[i] = sign * col[i];
            r.eigenvalues[size_t(blk) * s.k + j] = hw[size_t(blk) * b + c];
            const float* sc = hs.data() + size_t(blk) * views * b + size_t(c) * views;
            for (int vw = 0; vw < views; ++vw)
                r.scores[(size_t(blk) * views + vw) * s.k + j] = sign * sc[vw];
        }
    }
    return r;
}

} // namespace

GpuPcaResult gpuBlockPca(const float* data, int blocks, int views, int values, const GpuPcaSettings& s) {
    validate(blocks, views, values, s);
    Handles h;
    const auto t = Clock::now();
    DeviceBuffer<float> a(size_t(blocks) * size_t(views) * size_t(values));
    a.upload(data, a.count);
    check(cudaDeviceSynchronize(), "cudaDeviceSynchronize");
    const double upload = since(t);
    GpuPcaResult r = pcaOnDevice(h, a.ptr, blocks, views, values, s);
    r.uploadSeconds = upload;
    return r;
}

GpuPcaResult gpuSyntheticBlockPca(int blocks, int views, int values, int rank, const GpuPcaSettings& s) {
    validate(blocks, views, values, s);
    if (rank < 1) throw Error("gpu pca: synthetic rank must be at least 1");
    Handles h;
    const auto t = Clock::now();
    DeviceBuffer<float> a(size_t(blocks) * size_t(views) * size_t(values));
    DeviceBuffer<float> p(size_t(blocks) * size_t(values) * size_t(rank)),
        w(size_t(blocks) * size_t(rank) * size_t(views));
    startKernel<<<1024, 256>>>(p.ptr, p.count);
    startKernel<<<1024, 256>>>(w.ptr, w.count);
    scaleColumnsKernel<<<1024, 256>>>(w.ptr, rank, views, w.count);
    // A (values x views) = P (values x rank) W (rank x views), per block.
    gemmBatched(h.blas, CUBLAS_OP_N, CUBLAS_OP_N, values, views, rank, p.ptr, values,
                (long long)values * rank, w.ptr, rank, (long long)rank * views, a.ptr, values,
                (long long)values * views, blocks);
    offsetKernel<<<1024, 256>>>(a.ptr, a.count, 1e-3f);
    check(cudaDeviceSynchronize(), "cudaDeviceSynchronize");
    const double made = since(t);
    GpuPcaResult r = pcaOnDevice(h, a.ptr, blocks, views, values, s);
    r.uploadSeconds = made;
    return r;
}

struct GpuPcaContext::Impl {
    Handles handles;
};

GpuPcaContext::GpuPcaContext() {
    int devices = 0;
    if (cudaGetDeviceCount(&devices) != cudaSuccess || devices == 0) {
        cudaGetLastError();
        throw Error("gpu pca: no CUDA device");
    }
    mImpl = std::make_unique<Impl>();
}

GpuPcaContext::~GpuPcaContext() = default;

GpuPcaResult GpuPcaContext::run(float* deviceData, int blocks, int views, int values,
                                const GpuPcaSettings& s) {
    validate(blocks, views, values, s);
    return pcaOnDevice(mImpl->handles, deviceData, blocks, views, values, s);
}

} // namespace eigenpack
