# eigenpack_pipeline_cuda: the project's whole bake on the GPU (CUDA ray caster into the GPU
# bake), for the CLI's `bake --render-stream --device cuda` and the GPU machine's bench. Its test
# and the bench are plain executables (the GPU machine builds core + renderer + pipeline only).
add_library(eigenpack_pipeline_cuda src/BakeProjectCuda.cpp)
target_include_directories(eigenpack_pipeline_cuda PUBLIC include)
target_link_libraries(eigenpack_pipeline_cuda PUBLIC eigenpack_pipeline eigenpack_renderer_cuda eigenpack_cuda)
eigenpack_warnings(eigenpack_pipeline_cuda)

add_executable(raycast_cuda_bench ${PROJECT_SOURCE_DIR}/bench/cuda/RayCastBench.cpp)
target_link_libraries(raycast_cuda_bench PRIVATE eigenpack_pipeline_cuda)
target_compile_definitions(raycast_cuda_bench PRIVATE EIGENPACK_HAVE_GPU_BAKE)
eigenpack_warnings(raycast_cuda_bench)

add_executable(bake_cuda_tests ${PROJECT_SOURCE_DIR}/tests/cuda/BakeCuda_test.cpp)
target_link_libraries(bake_cuda_tests PRIVATE eigenpack_pipeline_cuda CUDA::cudart)
eigenpack_warnings(bake_cuda_tests)
if(EIGENPACK_BUILD_TESTS)
  enable_testing()
  add_test(NAME bake_cuda_tests COMMAND bake_cuda_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(bake_cuda_tests PROPERTIES SKIP_RETURN_CODE 77)
endif()
