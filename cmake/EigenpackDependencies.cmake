# All third-party packages, found once. Debian 12 package names are in scripts/install-deps.
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)

if(NOT EIGENPACK_CORE_ONLY)
  find_package(OpenEXR 3 REQUIRED CONFIG)
  find_package(CLI11 2 REQUIRED CONFIG)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
  # Codec baselines for `eigenpack report --compare` (core_io only; the pack reader needs none).
  find_package(astcenc REQUIRED CONFIG) # target astcenc::astcenc (libastcenc-dev)
  # BC1 (libsquish-dev). Its libsquish.pc says -I/include (a path that does not exist): find it by hand.
  find_path(SQUISH_INCLUDE_DIR squish.h REQUIRED)
  find_library(SQUISH_LIBRARY squish REQUIRED)
  add_library(Squish::squish UNKNOWN IMPORTED)
  set_target_properties(Squish::squish PROPERTIES IMPORTED_LOCATION ${SQUISH_LIBRARY})
  target_include_directories(Squish::squish SYSTEM INTERFACE ${SQUISH_INCLUDE_DIR})
  pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)     # zstd, measured against our rANS

  # Debian's split OpenCV packages ship no OpenCVConfig.cmake: find the modules by hand.
  find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  foreach(module core imgproc imgcodecs)
    find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
    add_library(OpenCV::${module} UNKNOWN IMPORTED)
    set_target_properties(OpenCV::${module} PROPERTIES IMPORTED_LOCATION ${OPENCV_${module}_LIBRARY})
    # SYSTEM: OpenCV 4.6 headers warn under C++20 / GCC 12.
    target_include_directories(OpenCV::${module} SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
  endforeach()
endif()

if(EIGENPACK_WITH_OPENCL AND NOT EIGENPACK_CORE_ONLY)
  find_package(OpenCL 3.0 REQUIRED)
  find_package(OpenCLHeaders)
  find_package(OpenCLHeadersCpp)
endif()

if(EIGENPACK_WITH_GUI AND NOT EIGENPACK_CORE_ONLY)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
  set(OpenGL_GL_PREFERENCE GLVND)
  find_package(OpenGL REQUIRED)
  find_package(glfw3 3.3 REQUIRED CONFIG)
endif()

if(EIGENPACK_WITH_CUDA)
  if(NOT DEFINED CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES 90) # H100/H200; "native" fails without a GPU
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
endif()

if(EIGENPACK_BUILD_TESTS)
  find_package(GTest REQUIRED CONFIG)
  include(GoogleTest)
endif()
if(EIGENPACK_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
