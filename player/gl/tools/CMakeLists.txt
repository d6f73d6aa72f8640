# eigenpack_gl_bench: headless GL reconstruction benchmark through EGL (no window library), the GL
# counterpart of cuda_bench on the same synthetic pack. Built only where EGL is found. On the GPU
# machine, which has neither this CMake configuration's dependencies nor GL headers,
# scripts/gl-bench-device.sh builds the same program with a plain g++ command line.
if(TARGET OpenGL::EGL)
  add_executable(eigenpack_gl_bench GlBench.cpp)
  target_link_libraries(eigenpack_gl_bench PRIVATE eigenpack_player_gl_headless eigenpack_core)
  eigenpack_warnings(eigenpack_gl_bench)
else()
  message(STATUS "EGL not found: eigenpack_gl_bench is not built")
endif()
