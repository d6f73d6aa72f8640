# eigenpack_core: view sets, image sets, cell PCA, packs, reconstruction, metrics.
# No window, no GL, no ImGui. Image files (EXR/PNG) live in eigenpack_core_io so the
# CORE_ONLY build (GPU machine, no OpenCV/OpenEXR) still has the numerics.
file(GLOB EIGENPACK_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp src/cpu/*.cpp)
add_library(eigenpack_core ${EIGENPACK_CORE_SOURCES})
target_include_directories(eigenpack_core PUBLIC include)
target_link_libraries(eigenpack_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
eigenpack_warnings(eigenpack_core)

if(NOT EIGENPACK_CORE_ONLY)
  file(GLOB EIGENPACK_CORE_IO_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
  add_library(eigenpack_core_io ${EIGENPACK_CORE_IO_SOURCES})
  target_link_libraries(eigenpack_core_io PUBLIC eigenpack_core
    PRIVATE OpenEXR::OpenEXR OpenCV::core OpenCV::imgproc OpenCV::imgcodecs
    astcenc::astcenc Squish::squish PkgConfig::ZSTD)
  eigenpack_warnings(eigenpack_core_io)
endif()

# OpenCL reconstruction (OpenCL C 1.2 kernels embedded in the source).
if(EIGENPACK_WITH_OPENCL AND TARGET OpenCL::OpenCL)
  file(GLOB EIGENPACK_OPENCL_SOURCES CONFIGURE_DEPENDS src/opencl/*.cpp)
  add_library(eigenpack_opencl ${EIGENPACK_OPENCL_SOURCES})
  target_link_libraries(eigenpack_opencl PUBLIC eigenpack_core PRIVATE OpenCL::OpenCL)
  target_compile_definitions(eigenpack_opencl PRIVATE CL_TARGET_OPENCL_VERSION=120)
  eigenpack_warnings(eigenpack_opencl)
endif()

# CUDA reconstruction + GPU PCA (optional). The test and the benchmark are plain executables so
# the GPU machine (core only, perhaps no GoogleTest / Google Benchmark) can build them.
if(EIGENPACK_WITH_CUDA)
  file(GLOB EIGENPACK_CUDA_SOURCES CONFIGURE_DEPENDS src/cuda/*.cu)
  add_library(eigenpack_cuda ${EIGENPACK_CUDA_SOURCES})
  target_link_libraries(eigenpack_cuda PUBLIC eigenpack_core PRIVATE CUDA::cudart CUDA::cublas CUDA::cusolver)
  set_target_properties(eigenpack_cuda PROPERTIES CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON)
  target_compile_options(eigenpack_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-Wall,-Wextra>)
  if(EIGENPACK_WERROR)
    target_compile_options(eigenpack_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-Werror=all-warnings>)
  endif()

  add_executable(cuda_tests ${PROJECT_SOURCE_DIR}/tests/cuda/Cuda_test.cpp)
  target_link_libraries(cuda_tests PRIVATE eigenpack_cuda)
  eigenpack_warnings(cuda_tests)
  add_executable(cuda_bench ${PROJECT_SOURCE_DIR}/bench/cuda/CudaBench.cpp)
  target_link_libraries(cuda_bench PRIVATE eigenpack_cuda)
  eigenpack_warnings(cuda_bench)
  if(EIGENPACK_BUILD_TESTS)
    enable_testing() # the top level enables it only after this directory
    add_test(NAME cuda_tests COMMAND cuda_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(cuda_tests PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endif()
