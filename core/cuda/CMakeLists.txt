# eigenpack_cuda: CUDA reconstruction + GPU PCA (optional). The test and the benchmark are plain
# executables so the GPU machine (core only, perhaps no GoogleTest / Google Benchmark) can build them.
# The streaming GPU bake (CudaBake) shares the CPU bake's private per-block code (core/src/BakeDetail.h).
file(GLOB EIGENPACK_CUDA_SOURCES CONFIGURE_DEPENDS src/*.cu src/*.cpp)
add_library(eigenpack_cuda ${EIGENPACK_CUDA_SOURCES})
target_include_directories(eigenpack_cuda PUBLIC include PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_link_libraries(eigenpack_cuda PUBLIC eigenpack_core PRIVATE CUDA::cudart CUDA::cublas)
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
