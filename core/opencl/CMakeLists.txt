# eigenpack_opencl: OpenCL reconstruction (OpenCL C 1.2 kernels embedded in the source).
file(GLOB EIGENPACK_OPENCL_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(eigenpack_opencl ${EIGENPACK_OPENCL_SOURCES})
target_include_directories(eigenpack_opencl PUBLIC include)
target_link_libraries(eigenpack_opencl PUBLIC eigenpack_core PRIVATE OpenCL::OpenCL)
target_compile_definitions(eigenpack_opencl PRIVATE CL_TARGET_OPENCL_VERSION=120)
eigenpack_warnings(eigenpack_opencl)
