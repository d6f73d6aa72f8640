// CUDA / cuBLAS / cuSOLVER status checks that throw eigenpack::Error naming the call.
#pragma once

#include "eigenpack/player/Error.h"

#include <cuda_runtime.h>
#include <string>

namespace eigenpack::cuda {

inline void check(cudaError_t status, const char* call) {
    if (status != cudaSuccess)
        throw Error(
            std::string("cuda: ").append(call).append(" failed: ").append(cudaGetErrorString(status)));
}

inline void checkCode(int status, const char* call) {
    if (status != 0)
        throw Error(std::string("cuda: ")
                        .append(call)
                        .append(" failed (status ")
                        .append(std::to_string(status))
                        .append(")"));
}

// A device buffer of T, freed on destruction.
template <typename T> struct DeviceBuffer {
    T* ptr = nullptr;
    size_t count = 0;
    DeviceBuffer() = default;
    explicit DeviceBuffer(size_t n) : count(n) {
        check(cudaMalloc(&ptr, (n == 0 ? 1 : n) * sizeof(T)), "cudaMalloc");
    }
    DeviceBuffer(const DeviceBuffer&) = delete;
    DeviceBuffer& operator=(const DeviceBuffer&) = delete;
    DeviceBuffer(DeviceBuffer&& o) noexcept : ptr(o.ptr), count(o.count) { o.ptr = nullptr; }
    DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
        std::swap(ptr, o.ptr);
        std::swap(count, o.count);
        return *this;
    }
    ~DeviceBuffer() {
        if (ptr) cudaFree(ptr);
    }
    void upload(const T* host, size_t n) {
        check(cudaMemcpy(ptr, host, n * sizeof(T), cudaMemcpyHostToDevice), "cudaMemcpy");
    }
    void download(T* host, size_t n) const {
        check(cudaMemcpy(host, ptr, n * sizeof(T), cudaMemcpyDeviceToHost), "cudaMemcpy");
    }
};

} // namespace eigenpack::cuda
