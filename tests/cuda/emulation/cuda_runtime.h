// A sequential host stand-in for the few CUDA runtime calls and device built-ins that
// renderer/cuda/src/CudaRayCaster.cu uses, so that file compiles as C++ on a machine without
// nvcc and its host logic (tables, batches, bands, copies) runs against the CPU caster:
// scripts/raycast-emulated.sh. Not CUDA: one thread at a time, no warps (a lane adds its own
// counts), "device" memory is host memory. Never part of a build.
#pragma once
#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#define __host__
#define __device__
#define __global__
#define __forceinline__ inline
struct uint3s {
    unsigned x, y, z;
};
inline uint3s blockIdx, threadIdx, blockDim;
struct dim3 {
    unsigned x, y, z;
    dim3(unsigned a = 1, unsigned b = 1, unsigned c = 1) : x(a), y(b), z(c) {}
};
struct float4 {
    float x, y, z, w;
};
inline float4 make_float4(float a, float b, float c, float d) {
    return {a, b, c, d};
}
enum cudaError_t { cudaSuccess = 0, cudaErrorMemoryAllocation = 2 };
enum cudaMemcpyKind { cudaMemcpyHostToDevice, cudaMemcpyDeviceToHost };
struct CUevent_st {
    std::chrono::steady_clock::time_point t;
};
typedef CUevent_st* cudaEvent_t;
struct cudaDeviceProp {
    char name[256];
};
inline cudaError_t cudaMalloc(void** p, size_t n) {
    *p = std::malloc(n);
    std::memset(*p, 0x7f, n);
    return *p ? cudaSuccess : cudaErrorMemoryAllocation;
}
inline cudaError_t cudaFree(void* p) {
    std::free(p);
    return cudaSuccess;
}
inline cudaError_t cudaMemcpy(void* d, const void* s, size_t n, cudaMemcpyKind) {
    std::memcpy(d, s, n);
    return cudaSuccess;
}
inline cudaError_t cudaMemset(void* d, int v, size_t n) {
    std::memset(d, v, n);
    return cudaSuccess;
}
inline cudaError_t cudaEventCreate(cudaEvent_t* e) {
    *e = new CUevent_st;
    return cudaSuccess;
}
inline cudaError_t cudaEventDestroy(cudaEvent_t e) {
    delete e;
    return cudaSuccess;
}
inline cudaError_t cudaEventRecord(cudaEvent_t e, void* = nullptr) {
    e->t = std::chrono::steady_clock::now();
    return cudaSuccess;
}
inline cudaError_t cudaEventSynchronize(cudaEvent_t) {
    return cudaSuccess;
}
inline cudaError_t cudaEventElapsedTime(float* ms, cudaEvent_t a, cudaEvent_t b) {
    *ms = std::chrono::duration<float, std::milli>(b->t - a->t).count();
    return cudaSuccess;
}
inline cudaError_t cudaGetLastError() {
    return cudaSuccess;
}
inline cudaError_t cudaGetDeviceCount(int* n) {
    *n = 1;
    return cudaSuccess;
}
inline cudaError_t cudaGetDeviceProperties(cudaDeviceProp* p, int) {
    std::strcpy(p->name, "host emulation");
    return cudaSuccess;
}
inline const char* cudaGetErrorString(cudaError_t) {
    return "emulated error";
}
// Sequential threads: no warp partners, so each thread adds its own counts (lane test bypassed).
inline unsigned long long __shfl_down_sync(unsigned, unsigned long long, int) {
    return 0;
}
inline unsigned long long atomicAdd(unsigned long long* p, unsigned long long v) {
    auto o = *p;
    *p += v;
    return o;
}
#define EMU_LAUNCH(kernel, grid, block, ...)                                                                 \
    for (unsigned bz = 0; bz < grid.z; ++bz)                                                                 \
        for (unsigned by = 0; by < grid.y; ++by)                                                             \
            for (unsigned bx = 0; bx < grid.x; ++bx)                                                         \
                for (unsigned ty = 0; ty < block.y; ++ty)                                                    \
                    for (unsigned tx = 0; tx < block.x; ++tx) {                                              \
                        blockIdx = {bx, by, bz};                                                             \
                        threadIdx = {tx, ty, 0};                                                             \
                        kernel(__VA_ARGS__);                                                                 \
                    }
