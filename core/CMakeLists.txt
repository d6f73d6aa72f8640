# eigenpack_core: view sets, image sets, cell PCA, packs, reconstruction, metrics.
# No window, no GL, no ImGui. Image files (EXR/PNG) live in eigenpack_core_io so the
# CORE_ONLY build (GPU machine, no OpenCV/OpenEXR) still has the numerics.
file(GLOB EIGENPACK_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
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
