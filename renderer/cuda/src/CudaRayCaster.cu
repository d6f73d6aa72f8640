// CUDA ray caster (CudaRayCaster.h): the kernel is a loop-free wrapper around marchRay.
//
// Why global memory and not a 3D texture: the hardware's trilinear filter has 8-bit weights,
// which would not match the CPU's images; the padded float volume read through the read-only
// cache keeps the CPU's arithmetic, and a 16 x 16 pixel block's neighbouring rays walk
// neighbouring voxels (the same locality the CPU's tiles rely on).
#include "eigenpack/cuda/CudaRayCaster.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/RayCasterShared.h"

#include <algorithm>
#include <chrono>
#include <cuda_runtime.h>
#include <string>

namespace eigenpack {

namespace {

void check(cudaError_t status, const char* call) {
    if (status != cudaSuccess)
        throw Error(std::string("cuda ray caster: ")
                        .append(call)
                        .append(" failed: ")
                        .append(cudaGetErrorString(status)));
}

template <typename T> T* deviceCopy(const T* host, size_t count) {
    T* ptr = nullptr;
    check(cudaMalloc(reinterpret_cast<void**>(&ptr), std::max<size_t>(count, 1) * sizeof(T)), "cudaMalloc");
    if (count > 0) check(cudaMemcpy(ptr, host, count * sizeof(T), cudaMemcpyHostToDevice), "cudaMemcpy");
    return ptr;
}

constexpr int kBlockX = 16, kBlockY = 16;
constexpr size_t kDefaultImageBytes = size_t(512) << 20;

// One thread per pixel of rows [firstRow, firstRow + rowCount) of view blockIdx.z of the batch;
// out is batch x rowCount x width float4. counters: rays, samples, lookups (warp-reduced adds).
__global__ void marchKernel(VolumeView volume, BrickView bricks, TfLut lut, MarchParams march,
                            const Camera* __restrict__ cameras, const CameraFrame* __restrict__ frames,
                            int width, int height, int firstRow, int rowCount, int jitter, uint32_t seed,
                            float4* out, unsigned long long* counters) {
    const int x = int(blockIdx.x) * kBlockX + int(threadIdx.x);
    const int y = int(blockIdx.y) * kBlockY + int(threadIdx.y);
    const int view = int(blockIdx.z);
    unsigned long long hit = 0, samples = 0, lookups = 0;
    if (x < width && y < rowCount) {
        const int row = firstRow + y;
        const Ray ray = cameraRay(cameras[view], frames[view], x, row, width, height);
        const float j = jitter ? pixelJitter(uint32_t(x), uint32_t(row), seed) : 0.5f;
        const RaySample s = marchRay(volume, bricks, lut, march, ray, j);
        out[(size_t(view) * size_t(rowCount) + size_t(y)) * size_t(width) + size_t(x)] =
            make_float4(s.r, s.g, s.b, s.a);
        hit = s.hit ? 1 : 0;
        samples = s.samples;
        lookups = s.brickLookups;
    }
    for (int offset = 16; offset > 0; offset >>= 1) {
        hit += __shfl_down_sync(0xffffffffu, hit, offset);
        samples += __shfl_down_sync(0xffffffffu, samples, offset);
        lookups += __shfl_down_sync(0xffffffffu, lookups, offset);
    }
    if (((threadIdx.y * kBlockX + threadIdx.x) & 31u) == 0) {
        atomicAdd(&counters[0], hit);
        atomicAdd(&counters[1], samples);
        atomicAdd(&counters[2], lookups);
    }
}

} // namespace

struct CudaRayCaster::Impl {
    RayCaster::SharedViews views; // pointers repointed at the device copies
    // The volume as the CPU caster holds it (VolumeView): one of floats, 16-bit or 8-bit levels.
    float* volume = nullptr;
    uint16_t* levels = nullptr;
    uint8_t* levels8 = nullptr;
    uint8_t* skip = nullptr;
    int* brickOf[3] = {nullptr, nullptr, nullptr};
    float* lut = nullptr;
    bool jitter = false;
    uint32_t seed = 1;
    int batchViews = 0;
    size_t pixelsPerView = 0; // of the image buffer's current layout
    float4* images = nullptr; // batchViews x (the largest band asked) pixels
    size_t imagePixels = 0;
    Camera* cameras = nullptr;
    CameraFrame* frames = nullptr;
    unsigned long long* counters = nullptr;
    cudaEvent_t start = nullptr, stop = nullptr;

    ~Impl() {
        cudaFree(volume);
        cudaFree(levels);
        cudaFree(levels8);
        cudaFree(skip);
        for (int* p : brickOf)
            cudaFree(p);
        cudaFree(lut);
        cudaFree(images);
        cudaFree(cameras);
        cudaFree(frames);
        cudaFree(counters);
        if (start) cudaEventDestroy(start);
        if (stop) cudaEventDestroy(stop);
    }

    void ensureImages(size_t pixels) {
        if (pixels <= imagePixels) return;
        cudaFree(images);
        images = nullptr;
        imagePixels = 0;
        check(cudaMalloc(reinterpret_cast<void**>(&images), pixels * sizeof(float4)), "cudaMalloc (images)");
        imagePixels = pixels;
    }

    // Renders cameras [first, first + count) into `images`; adds to stats.
    void launch(const Camera* hostCameras, int count, int width, int height, int firstRow, int rowCount,
                CudaRenderStats* stats, float4* out = nullptr) {
        std::vector<CameraFrame> hostFrames(static_cast<size_t>(count));
        for (int i = 0; i < count; ++i)
            hostFrames[size_t(i)] = cameraFrame(hostCameras[i]); // on the host, as the CPU caster does
        check(cudaMemcpy(cameras, hostCameras, size_t(count) * sizeof(Camera), cudaMemcpyHostToDevice),
              "cudaMemcpy (cameras)");
        check(cudaMemcpy(frames, hostFrames.data(), size_t(count) * sizeof(CameraFrame),
                         cudaMemcpyHostToDevice),
              "cudaMemcpy (frames)");
        check(cudaMemset(counters, 0, 3 * sizeof(unsigned long long)), "cudaMemset");
        const dim3 block(kBlockX, kBlockY, 1);
        const dim3 grid(unsigned((width + kBlockX - 1) / kBlockX),
                        unsigned((rowCount + kBlockY - 1) / kBlockY), unsigned(count));
        check(cudaEventRecord(start), "cudaEventRecord");
        marchKernel<<<grid, block>>>(views.volume, views.bricks, views.lut, views.march, cameras, frames,
                                     width, height, firstRow, rowCount, jitter ? 1 : 0, seed,
                                     out ? out : images, counters);
        check(cudaGetLastError(), "marchKernel launch");
        check(cudaEventRecord(stop), "cudaEventRecord");
        check(cudaEventSynchronize(stop), "marchKernel");
        float ms = 0;
        check(cudaEventElapsedTime(&ms, start, stop), "cudaEventElapsedTime");
        unsigned long long c[3] = {0, 0, 0};
        check(cudaMemcpy(c, counters, sizeof c, cudaMemcpyDeviceToHost), "cudaMemcpy (counters)");
        if (stats) {
            stats->rays += c[0];
            stats->samples += c[1];
            stats->brickLookups += c[2];
            stats->kernelSeconds += double(ms) / 1000.0;
            ++stats->launches;
        }
    }

    // The device's camera and frame arrays, allocated on first use for the most one launch takes.
    void ensureCameras() {
        if (cameras) return;
        check(cudaMalloc(reinterpret_cast<void**>(&cameras), 65535 * sizeof(Camera)), "cudaMalloc");
        check(cudaMalloc(reinterpret_cast<void**>(&frames), 65535 * sizeof(CameraFrame)), "cudaMalloc");
    }

    void checkSizes(size_t views, int width, int height, int firstRow, int rowCount) const {
        if (width <= 0 || height <= 0)
            throw Error("cuda ray caster: image size must be positive, got " + std::to_string(width) + "x" +
                        std::to_string(height));
        if (firstRow < 0 || rowCount < 1 || rowCount > height - firstRow)
            throw Error("cuda ray caster: rows " + std::to_string(firstRow) + " + " +
                        std::to_string(rowCount) + " do not lie inside the " + std::to_string(height) +
                        " rows of the image");
        if (views == 0) throw Error("cuda ray caster: no cameras");
    }

    int batchFor(int width, int rowCount) const {
        if (batchViews > 0) return batchViews;
        const size_t perView = size_t(width) * size_t(rowCount) * sizeof(float4);
        return int(std::clamp<size_t>(kDefaultImageBytes / perView, 1, 65535));
    }
};

CudaRayCaster::CudaRayCaster(const RayCaster& caster, int batchViews) : mImpl(std::make_unique<Impl>()) {
    if (deviceCount() == 0) throw Error("cuda ray caster: no CUDA device");
    if (batchViews < 0 || batchViews > 65535)
        throw Error("cuda ray caster: batchViews must lie in [0, 65535], got " + std::to_string(batchViews));
    Impl& m = *mImpl;
    m.views = caster.sharedViews();
    const size_t voxels = caster.paddedVoxelCount();
    if (m.views.volume.data) m.volume = deviceCopy(m.views.volume.data, voxels);
    if (m.views.volume.levels) m.levels = deviceCopy(m.views.volume.levels, voxels);
    if (m.views.volume.levels8) m.levels8 = deviceCopy(m.views.volume.levels8, voxels);
    m.skip = deviceCopy(m.views.bricks.skip, caster.brickCount());
    for (int k = 0; k < 3; ++k)
        m.brickOf[k] = deviceCopy(m.views.bricks.brickOf[k], caster.brickOfCount(k));
    m.lut = deviceCopy(m.views.lut.rgba, caster.lutFloatCount());
    m.views.volume.data = m.volume;
    m.views.volume.levels = m.levels;
    m.views.volume.levels8 = m.levels8;
    m.views.bricks.skip = m.skip;
    for (int k = 0; k < 3; ++k)
        m.views.bricks.brickOf[k] = m.brickOf[k];
    m.views.lut.rgba = m.lut;
    m.jitter = caster.settings().jitter;
    m.seed = caster.settings().jitterSeed;
    m.batchViews = batchViews;
    check(cudaMalloc(reinterpret_cast<void**>(&m.counters), 3 * sizeof(unsigned long long)), "cudaMalloc");
    check(cudaEventCreate(&m.start), "cudaEventCreate");
    check(cudaEventCreate(&m.stop), "cudaEventCreate");
}

CudaRayCaster::~CudaRayCaster() = default;

int CudaRayCaster::deviceCount() {
    int n = 0;
    if (cudaGetDeviceCount(&n) != cudaSuccess) {
        cudaGetLastError(); // clear the sticky "no driver" error
        return 0;
    }
    return n;
}

std::string CudaRayCaster::deviceName() {
    if (deviceCount() == 0) return "none";
    cudaDeviceProp prop{};
    if (cudaGetDeviceProperties(&prop, 0) != cudaSuccess) return "unknown";
    return prop.name;
}

void CudaRayCaster::renderRowsOnDevice(const std::vector<Camera>& cameras, int width, int height,
                                       int firstRow, int rowCount, CudaRenderStats* stats) {
    Impl& m = *mImpl;
    m.checkSizes(cameras.size(), width, height, firstRow, rowCount);
    const int batch = int(std::min<size_t>(size_t(m.batchFor(width, rowCount)), cameras.size()));
    const size_t pixels = size_t(width) * size_t(rowCount);
    m.ensureImages(pixels * size_t(batch));
    m.ensureCameras();
    for (size_t first = 0; first < cameras.size(); first += size_t(batch)) {
        const int count = int(std::min(cameras.size() - first, size_t(batch)));
        m.launch(cameras.data() + first, count, width, height, firstRow, rowCount, stats);
    }
}

void CudaRayCaster::renderRowsInto(const std::vector<Camera>& cameras, int width, int height, int firstRow,
                                   int rowCount, float* deviceRgba, CudaRenderStats* stats) {
    Impl& m = *mImpl;
    m.checkSizes(cameras.size(), width, height, firstRow, rowCount);
    if (!deviceRgba) throw Error("cuda ray caster: no device buffer to render into");
    m.ensureCameras();
    const size_t pixels = size_t(width) * size_t(rowCount);
    // The caller's buffer holds every view: batches only bound a launch's grid (z <= 65535).
    const int batch = int(std::min<size_t>(m.batchViews > 0 ? size_t(m.batchViews) : 65535, cameras.size()));
    float4* out = reinterpret_cast<float4*>(deviceRgba);
    for (size_t first = 0; first < cameras.size(); first += size_t(batch)) {
        const int count = int(std::min(cameras.size() - first, size_t(batch)));
        m.launch(cameras.data() + first, count, width, height, firstRow, rowCount, stats,
                 out + first * pixels);
    }
}

void CudaRayCaster::renderRows(const std::vector<Camera>& cameras, int width, int height, int firstRow,
                               int rowCount, std::vector<ImageRGBA>& images, CudaRenderStats* stats) {
    Impl& m = *mImpl;
    m.checkSizes(cameras.size(), width, height, firstRow, rowCount);
    const int batch = int(std::min<size_t>(size_t(m.batchFor(width, rowCount)), cameras.size()));
    const size_t pixels = size_t(width) * size_t(rowCount);
    m.ensureImages(pixels * size_t(batch));
    m.ensureCameras();
    images.resize(cameras.size());
    for (size_t first = 0; first < cameras.size(); first += size_t(batch)) {
        const int count = int(std::min(cameras.size() - first, size_t(batch)));
        m.launch(cameras.data() + first, count, width, height, firstRow, rowCount, stats);
        const auto t0 = std::chrono::steady_clock::now();
        for (int i = 0; i < count; ++i) {
            ImageRGBA& img = images[first + size_t(i)];
            if (img.width != width || img.height != rowCount || img.rgba.size() != pixels * 4)
                img = ImageRGBA(width, rowCount);
            check(cudaMemcpy(img.rgba.data(), m.images + size_t(i) * pixels, pixels * sizeof(float4),
                             cudaMemcpyDeviceToHost),
                  "cudaMemcpy (images)");
        }
        if (stats)
            stats->copySeconds +=
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
}

} // namespace eigenpack
