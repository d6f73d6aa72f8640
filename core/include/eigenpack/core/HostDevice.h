// One macro so the same sampling / compositing code compiles for CPU and, later, CUDA.
#pragma once

#if defined(__CUDACC__)
#define EP_HOST_DEVICE __host__ __device__
#define EP_INLINE __forceinline__
#else
#define EP_HOST_DEVICE
#define EP_INLINE inline
#endif
