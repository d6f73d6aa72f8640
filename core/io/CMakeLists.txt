# eigenpack_core_io: image files (EXR/PNG), image-set folders, contact sheets and the codec
# baselines (ASTC, BC1, WebP/JPEG through OpenCV, zstd; video codecs through the ffmpeg command line).
file(GLOB EIGENPACK_CORE_IO_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(eigenpack_core_io ${EIGENPACK_CORE_IO_SOURCES})
target_include_directories(eigenpack_core_io PUBLIC include)
target_link_libraries(eigenpack_core_io PUBLIC eigenpack_core
  PRIVATE OpenEXR::OpenEXR OpenCV::core OpenCV::imgproc OpenCV::imgcodecs
  astcenc::astcenc Squish::squish PkgConfig::ZSTD)
eigenpack_warnings(eigenpack_core_io)
