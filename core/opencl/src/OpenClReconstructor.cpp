#include "eigenpack/opencl/OpenClReconstructor.h"

#include "eigenpack/player/Error.h"

#include <CL/cl.h>
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

namespace eigenpack {

namespace {

// OpenCL C 1.2. One work-group per block; item i of a block: value i = row 0 (the mean) +
// sum_j s_j * row j+1, rows tile-major as in RuntimePack.h, then scattered to its pixel channel.
const char* const kKernelSource = R"CLC(
#if BASIS_HALF
#define LOAD_BASIS(p, i) vload_half((i), (p))
typedef half basis_t;
#else
#define LOAD_BASIS(p, i) ((p)[(i)])
typedef float basis_t;
#endif

inline float reconstructValue(__global const basis_t* basis, __global const float* s, uint base, uint k) {
    float v = LOAD_BASIS(basis, base);
    for (uint j = 0; j < k; ++j) v = fma(LOAD_BASIS(basis, base + (j + 1) * 16), s[j], v);
    return v;
}

inline uchar toUnorm8(float v) {
    v = v > 0.0f ? v : 0.0f; /* NaN -> 0 */
    v = v < 1.0f ? v : 1.0f;
    return (uchar)(int)(v * 255.0f + 0.5f);
}

#define RECONSTRUCT_KERNEL(NAME, OUT_T, STORE)                                                        \
__kernel void NAME(__global const basis_t* basis, __global const uint* blocks,                       \
                   __global const float* scores, uint scoreBase, __global OUT_T* out, uint width) {   \
    __global const uint* d = blocks + get_group_id(0) * 6;                                           \
    const uint basisOffset = d[0], k = d[2] & 0xffffu;                                               \
    const uint bx = d[3] & 0xffffu, by = d[3] >> 16, w = d[4] & 0xffffu, h = d[4] >> 16;             \
    const uint fc = d[5] & 0xffu, cc = (d[5] >> 8) & 0xffu, empty = (d[5] >> 16) & 0xffu;            \
    __global const float* s = scores + scoreBase + d[1];                                             \
    const uint n = w * h * cc;                                                                       \
    for (uint i = get_local_id(0); i < n; i += get_local_size(0)) {                                  \
        float v = 0.0f;                                                                              \
        if (!empty) v = reconstructValue(basis, s, basisOffset + (i / 16) * (k + 1) * 16 + i % 16, k); \
        const uint c = i % cc, p = i / cc;                                                           \
        const size_t at = ((size_t)(by + p / w) * width + bx + p % w) * 4 + fc + c;                  \
        STORE;                                                                                       \
    }                                                                                                \
}

RECONSTRUCT_KERNEL(reconstructFloat, float, out[at] = v)
RECONSTRUCT_KERNEL(reconstructRgba8, uchar, out[at] = toUnorm8(v))

/* CPU devices: one work-item per tile, 16 lanes as one float16 vector (PoCL maps it to SIMD
   registers), the same fma order per lane as the kernels above. */
#if BASIS_HALF
#define LOAD_TILE(p, i) vload_half16(0, (p) + (i))
#else
#define LOAD_TILE(p, i) vload16(0, (p) + (i))
#endif

#define RECONSTRUCT_TILES_KERNEL(NAME, OUT_T, STORE)                                                  \
__kernel void NAME(__global const basis_t* basis, __global const uint* blocks,                       \
                   __global const float* scores, uint scoreBase, __global OUT_T* out, uint width) {   \
    __global const uint* d = blocks + get_group_id(0) * 6;                                           \
    const uint k = d[2] & 0xffffu, tiles = d[2] >> 16;                                               \
    const uint bx = d[3] & 0xffffu, by = d[3] >> 16, w = d[4] & 0xffffu, h = d[4] >> 16;             \
    const uint fc = d[5] & 0xffu, cc = (d[5] >> 8) & 0xffu, empty = (d[5] >> 16) & 0xffu;            \
    __global const float* s = scores + scoreBase + d[1];                                             \
    const uint n = w * h * cc;                                                                       \
    for (uint t = get_local_id(0); t * 16 < n; t += get_local_size(0)) {                             \
        float16 acc = (float16)(0.0f);                                                               \
        if (!empty && t < tiles) {                                                                   \
            const uint base = d[0] + t * (k + 1) * 16;                                               \
            acc = LOAD_TILE(basis, base);                                                            \
            for (uint j = 0; j < k; ++j) acc = fma(LOAD_TILE(basis, base + (j + 1) * 16), (float16)(s[j]), acc); \
        }                                                                                            \
        float lanes[16];                                                                             \
        vstore16(acc, 0, lanes);                                                                     \
        for (uint l = 0; l < 16 && t * 16 + l < n; ++l) {                                            \
            const uint i = t * 16 + l, c = i % cc, p = i / cc;                                       \
            const size_t at = ((size_t)(by + p / w) * width + bx + p % w) * 4 + fc + c;              \
            const float v = lanes[l];                                                                \
            STORE;                                                                                   \
        }                                                                                            \
    }                                                                                                \
}

RECONSTRUCT_TILES_KERNEL(reconstructTilesFloat, float, out[at] = v)
RECONSTRUCT_TILES_KERNEL(reconstructTilesRgba8, uchar, out[at] = toUnorm8(v))

__kernel void clearFloat(__global float* out) { out[get_global_id(0)] = 0.0f; }
__kernel void clearRgba8(__global uchar* out) { out[get_global_id(0)] = 0; }
)CLC";

void check(cl_int status, const char* call) {
    if (status != CL_SUCCESS)
        throw Error(std::string("opencl: ")
                        .append(call)
                        .append(" failed (error ")
                        .append(std::to_string(status))
                        .append(")"));
}

std::vector<cl_device_id> allDevices() {
    cl_uint platformCount = 0;
    if (clGetPlatformIDs(0, nullptr, &platformCount) != CL_SUCCESS || platformCount == 0) return {};
    std::vector<cl_platform_id> platforms(platformCount);
    check(clGetPlatformIDs(platformCount, platforms.data(), nullptr), "clGetPlatformIDs");
    std::vector<cl_device_id> gpus, others;
    for (cl_platform_id p : platforms) {
        cl_uint n = 0;
        if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &n) != CL_SUCCESS || n == 0) continue;
        std::vector<cl_device_id> devices(n);
        check(clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, n, devices.data(), nullptr), "clGetDeviceIDs");
        for (cl_device_id d : devices) {
            cl_device_type type = 0;
            check(clGetDeviceInfo(d, CL_DEVICE_TYPE, sizeof type, &type, nullptr), "clGetDeviceInfo");
            ((type & CL_DEVICE_TYPE_GPU) ? gpus : others).push_back(d);
        }
    }
    gpus.insert(gpus.end(), others.begin(), others.end());
    return gpus;
}

} // namespace

bool openClAvailable() {
    try {
        return !allDevices().empty();
    } catch (const Error&) {
        return false;
    }
}

struct OpenClReconstructor::State {
    const RuntimePack* pack = nullptr;
    cl_device_id device = nullptr;
    cl_context context = nullptr;
    cl_command_queue queue = nullptr;
    cl_program program = nullptr;
    cl_kernel kFloat = nullptr, kRgba8 = nullptr, kClearFloat = nullptr, kClearRgba8 = nullptr;
    cl_mem basis = nullptr, blocks = nullptr, scores = nullptr, outFloat = nullptr, outRgba8 = nullptr;
    size_t localSize = 64;
    bool tileKernels = false; // CPU devices: one work-item per tile

    ~State() {
        for (cl_mem m : {basis, blocks, scores, outFloat, outRgba8})
            if (m) clReleaseMemObject(m);
        for (cl_kernel k : {kFloat, kRgba8, kClearFloat, kClearRgba8})
            if (k) clReleaseKernel(k);
        if (program) clReleaseProgram(program);
        if (queue) clReleaseCommandQueue(queue);
        if (context) clReleaseContext(context);
    }

    cl_mem upload(const void* data, size_t bytes) {
        cl_int status = CL_SUCCESS;
        cl_mem m = clCreateBuffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes == 0 ? 4 : bytes,
                                  bytes == 0 ? nullptr : const_cast<void*>(data), &status);
        if (bytes == 0 && status == CL_INVALID_HOST_PTR) status = CL_SUCCESS;
        check(status, "clCreateBuffer");
        return m;
    }

    // Enqueues one frame (no wait).
    void enqueue(int view, OutputFormat format) {
        const size_t pixels = size_t(pack->imageWidth) * size_t(pack->imageHeight) * 4;
        cl_mem out = format == OutputFormat::Float32 ? outFloat : outRgba8;
        if (!pack->coversImage) {
            cl_kernel clear = format == OutputFormat::Float32 ? kClearFloat : kClearRgba8;
            check(clSetKernelArg(clear, 0, sizeof out, &out), "clSetKernelArg");
            check(clEnqueueNDRangeKernel(queue, clear, 1, nullptr, &pixels, nullptr, 0, nullptr, nullptr),
                  "clEnqueueNDRangeKernel");
        }
        if (pack->blocks.empty()) return;
        cl_kernel k = format == OutputFormat::Float32 ? kFloat : kRgba8;
        const cl_uint scoreBase = cl_uint(size_t(view) * pack->scoresPerView);
        const cl_uint width = cl_uint(pack->imageWidth);
        check(clSetKernelArg(k, 0, sizeof basis, &basis), "clSetKernelArg");
        check(clSetKernelArg(k, 1, sizeof blocks, &blocks), "clSetKernelArg");
        check(clSetKernelArg(k, 2, sizeof scores, &scores), "clSetKernelArg");
        check(clSetKernelArg(k, 3, sizeof scoreBase, &scoreBase), "clSetKernelArg");
        check(clSetKernelArg(k, 4, sizeof out, &out), "clSetKernelArg");
        check(clSetKernelArg(k, 5, sizeof width, &width), "clSetKernelArg");
        const size_t global = pack->blocks.size() * localSize;
        check(clEnqueueNDRangeKernel(queue, k, 1, nullptr, &global, &localSize, 0, nullptr, nullptr),
              "clEnqueueNDRangeKernel");
    }
};

OpenClReconstructor::OpenClReconstructor(const RuntimePack& pack)
    : ReconstructionBackend(pack.imageWidth, pack.imageHeight), mState(std::make_unique<State>()) {
    State& s = *mState;
    s.pack = &pack;
    const std::vector<cl_device_id> devices = allDevices();
    if (devices.empty()) throw Error("opencl: no OpenCL platform offers a device");
    s.device = devices.front();
    cl_int status = CL_SUCCESS;
    s.context = clCreateContext(nullptr, 1, &s.device, nullptr, nullptr, &status);
    check(status, "clCreateContext");
    s.queue = clCreateCommandQueue(s.context, s.device, 0, &status);
    check(status, "clCreateCommandQueue");
    const char* source = kKernelSource;
    s.program = clCreateProgramWithSource(s.context, 1, &source, nullptr, &status);
    check(status, "clCreateProgramWithSource");
    const std::string options =
        std::string("-cl-std=CL1.2 -DBASIS_HALF=") + (pack.storage == StorageType::Float16 ? "1" : "0");
    if (clBuildProgram(s.program, 1, &s.device, options.c_str(), nullptr, nullptr) != CL_SUCCESS) {
        size_t size = 0;
        clGetProgramBuildInfo(s.program, s.device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &size);
        std::string log(size, '\0');
        clGetProgramBuildInfo(s.program, s.device, CL_PROGRAM_BUILD_LOG, size, log.data(), nullptr);
        throw Error("opencl: the reconstruction kernels did not build: " + log);
    }
    cl_device_type type = 0;
    check(clGetDeviceInfo(s.device, CL_DEVICE_TYPE, sizeof type, &type, nullptr), "clGetDeviceInfo");
    s.tileKernels = (type & CL_DEVICE_TYPE_CPU) != 0;
    s.kFloat =
        clCreateKernel(s.program, s.tileKernels ? "reconstructTilesFloat" : "reconstructFloat", &status);
    check(status, "clCreateKernel");
    s.kRgba8 =
        clCreateKernel(s.program, s.tileKernels ? "reconstructTilesRgba8" : "reconstructRgba8", &status);
    check(status, "clCreateKernel");
    s.kClearFloat = clCreateKernel(s.program, "clearFloat", &status);
    check(status, "clCreateKernel");
    s.kClearRgba8 = clCreateKernel(s.program, "clearRgba8", &status);
    check(status, "clCreateKernel");
    size_t maxLocal = 0;
    check(clGetKernelWorkGroupInfo(s.kFloat, s.device, CL_KERNEL_WORK_GROUP_SIZE, sizeof maxLocal, &maxLocal,
                                   nullptr),
          "clGetKernelWorkGroupInfo");
    s.localSize = std::max<size_t>(1, std::min<size_t>(s.tileKernels ? 8 : 64, maxLocal));

    if (pack.storage == StorageType::Float16)
        s.basis = s.upload(pack.basis16.data(), pack.basis16.size() * 2);
    else
        s.basis = s.upload(pack.basis32.data(), pack.basis32.size() * 4);
    s.blocks = s.upload(pack.blocks.data(), pack.blocks.size() * sizeof(RuntimeBlock));
    s.scores = s.upload(pack.scores.data(), pack.scores.size() * 4);
    const size_t values = size_t(pack.imageWidth) * size_t(pack.imageHeight) * 4;
    s.outFloat = clCreateBuffer(s.context, CL_MEM_WRITE_ONLY, values * 4, nullptr, &status);
    check(status, "clCreateBuffer");
    s.outRgba8 = clCreateBuffer(s.context, CL_MEM_WRITE_ONLY, values, nullptr, &status);
    check(status, "clCreateBuffer");
}

OpenClReconstructor::~OpenClReconstructor() = default;

std::string OpenClReconstructor::name() const {
    return mState->tileKernels ? "opencl-tiles" : "opencl";
}

std::string OpenClReconstructor::deviceName() const {
    char name[256] = {};
    clGetDeviceInfo(mState->device, CL_DEVICE_NAME, sizeof name - 1, name, nullptr);
    return name;
}

void OpenClReconstructor::reconstruct(int view, float* out) {
    checkView(*mState->pack, view);
    mState->enqueue(view, OutputFormat::Float32);
    const size_t bytes = size_t(width()) * size_t(height()) * 16;
    check(clEnqueueReadBuffer(mState->queue, mState->outFloat, CL_TRUE, 0, bytes, out, 0, nullptr, nullptr),
          "clEnqueueReadBuffer");
}

void OpenClReconstructor::reconstructRgba8(int view, uint8_t* out) {
    checkView(*mState->pack, view);
    mState->enqueue(view, OutputFormat::Rgba8);
    const size_t bytes = size_t(width()) * size_t(height()) * 4;
    check(clEnqueueReadBuffer(mState->queue, mState->outRgba8, CL_TRUE, 0, bytes, out, 0, nullptr, nullptr),
          "clEnqueueReadBuffer");
}

double OpenClReconstructor::timeFrames(int firstView, int frames, OutputFormat format) {
    checkView(*mState->pack, firstView);
    check(clFinish(mState->queue), "clFinish");
    const auto start = std::chrono::steady_clock::now();
    for (int f = 0; f < frames; ++f)
        mState->enqueue((firstView + f) % mState->pack->viewCount, format);
    check(clFinish(mState->queue), "clFinish");
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

} // namespace eigenpack
