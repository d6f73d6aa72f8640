# eigenpack_renderer_cuda: the ray caster's per-ray code (RayCasterShared.h) as a CUDA kernel
# (optional, EIGENPACK_WITH_CUDA). Its test and its bench are plain executables so the GPU
# machine's core-only build (no GoogleTest / Google Benchmark) builds them. The bench that bakes
# projects on the device lives with the GPU bake (studio/pipeline/cuda).
file(GLOB EIGENPACK_RENDERER_CUDA_SOURCES CONFIGURE_DEPENDS src/*.cu)
add_library(eigenpack_renderer_cuda ${EIGENPACK_RENDERER_CUDA_SOURCES})
target_include_directories(eigenpack_renderer_cuda PUBLIC include)
target_link_libraries(eigenpack_renderer_cuda PUBLIC eigenpack_renderer PRIVATE CUDA::cudart)
set_target_properties(eigenpack_renderer_cuda PROPERTIES CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON)
# --fmad=false: the CPU ray caster fuses no multiply-adds but those RayCasterShared.h writes out
# (epFma, fmaf: fused on the device too; RayCaster.cpp is compiled with -ffp-contract=off), so the
# kernel rounds every product and sum as the CPU does. Relaxed constexpr: Math.h's degToRad is a
# plain constexpr function.
target_compile_options(eigenpack_renderer_cuda PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false --expt-relaxed-constexpr -Xcompiler=-Wall,-Wextra>)
if(EIGENPACK_WERROR)
  target_compile_options(eigenpack_renderer_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-Werror=all-warnings>)
endif()

add_executable(raycast_cuda_tests ${PROJECT_SOURCE_DIR}/tests/cuda/RayCasterCuda_test.cpp)
target_link_libraries(raycast_cuda_tests PRIVATE eigenpack_renderer_cuda)
eigenpack_warnings(raycast_cuda_tests)
if(EIGENPACK_BUILD_TESTS)
  enable_testing()
  add_test(NAME raycast_cuda_tests COMMAND raycast_cuda_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(raycast_cuda_tests PROPERTIES SKIP_RETURN_CODE 77)
endif()
