cmake_minimum_required(VERSION 3.25)
project(EigenpackStudio VERSION 0.1.0 LANGUAGES C CXX)

# Optional parts switch whole subtrees off cleanly.
option(EIGENPACK_WITH_GUI "Build the ImGui studio (GLFW + OpenGL 3.3)" ON)
option(EIGENPACK_WITH_OPENCL "Build the OpenCL reconstruction backend" ON)
option(EIGENPACK_WITH_CUDA "Build the CUDA backends (needs the CUDA toolkit)" OFF)
option(EIGENPACK_CORE_ONLY "Build only core + renderer without OpenCV/ImGui (GPU machine)" OFF)
option(EIGENPACK_WERROR "Treat warnings as errors (CI)" OFF)
option(EIGENPACK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EIGENPACK_BUILD_BENCH "Build the benchmarks" ON)
option(EIGENPACK_NATIVE "Optimise for this machine's CPU (-march=native: AVX2/FMA where present)" ON)
# Sanitizers (docs/reliability.md): EIGENPACK_SANITIZE=address,undefined instruments every target
# (UBSan findings abort: -fno-sanitize-recover); EIGENPACK_FUZZ=ON (clang only) adds libFuzzer's
# coverage instrumentation to that and builds the harnesses in tests/fuzz (target `fuzzers`).
set(EIGENPACK_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")
option(EIGENPACK_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang; implies address,undefined)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

if(EIGENPACK_NATIVE)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-march=native>)
endif()

if(EIGENPACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "EIGENPACK_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14 CC=clang-14")
  endif()
  if(NOT EIGENPACK_SANITIZE)
    set(EIGENPACK_SANITIZE "address,undefined")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(EIGENPACK_SANITIZE)
  add_compile_options(-fsanitize=${EIGENPACK_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${EIGENPACK_SANITIZE} -fno-sanitize-recover=all)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(EigenpackDependencies)
include(EigenpackWarnings)

add_subdirectory(player)
add_subdirectory(core)
add_subdirectory(renderer)
if(NOT EIGENPACK_CORE_ONLY)
  add_subdirectory(studio)
elseif(EIGENPACK_WITH_CUDA)
  add_subdirectory(studio/pipeline) # core + renderer only: the GPU ray caster's bench bakes projects
endif()
if(EIGENPACK_WITH_CUDA)
  add_subdirectory(renderer/cuda) # the ray caster on the GPU (after the pipeline: its bench bakes)
endif()
# The GPU player: GL reconstruction library, desktop player, minimal example (GLFW + OpenGL).
if(EIGENPACK_WITH_GUI AND NOT EIGENPACK_CORE_ONLY)
  add_subdirectory(player/gl)
  add_subdirectory(studio/examples)
endif()
# The web player (WebAssembly + WebGL2; on when emcc is found). After studio/, so the CLI's
# export-web learns where the built page is.
add_subdirectory(player/web)

if(EIGENPACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EIGENPACK_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(EIGENPACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
