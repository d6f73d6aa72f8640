# eigenpack_renderer: volumes, volume files, transfer functions, the ray caster. No project
# document and no bake types (those are the pipeline's, studio/pipeline).
file(GLOB EIGENPACK_RENDERER_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(eigenpack_renderer ${EIGENPACK_RENDERER_SOURCES})
target_include_directories(eigenpack_renderer PUBLIC include)
target_link_libraries(eigenpack_renderer PUBLIC eigenpack_core PRIVATE ZLIB::ZLIB)
# OpenVDB (VdbIo.cpp) and GDCM (DicomIo.cpp): PUBLIC definitions so the tests know what to expect.
if(EIGENPACK_HAVE_OPENVDB)
  target_link_libraries(eigenpack_renderer PRIVATE OpenVDB::openvdb)
  target_compile_definitions(eigenpack_renderer PUBLIC EIGENPACK_WITH_OPENVDB=1)
  # Blosc (libblosc-dev, a dependency of libopenvdb-dev): VdbPrecheck.cpp decodes a .vdb tree's
  # blosc blocks before OpenVDB does (OpenVDB 10 leaks a node when decoding one throws).
  find_path(EIGENPACK_BLOSC_INCLUDE_DIR blosc.h)
  find_library(EIGENPACK_BLOSC_LIBRARY blosc)
  if(EIGENPACK_BLOSC_INCLUDE_DIR AND EIGENPACK_BLOSC_LIBRARY)
    target_include_directories(eigenpack_renderer SYSTEM PRIVATE ${EIGENPACK_BLOSC_INCLUDE_DIR})
    target_link_libraries(eigenpack_renderer PRIVATE ${EIGENPACK_BLOSC_LIBRARY})
    target_compile_definitions(eigenpack_renderer PRIVATE EIGENPACK_WITH_BLOSC=1)
  else()
    message(WARNING "OpenVDB without blosc.h / libblosc: the .vdb structural check cannot decode "
                    "blosc blocks (install libblosc-dev)")
  endif()
  # Sanitized clang builds: the TBB headers OpenVDB includes break UBSan's alignment check on every
  # read (cmake/sanitize-ignore-tbb.txt); the sources that include OpenVDB exempt those headers.
  if(EIGENPACK_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    set(EIGENPACK_OPENVDB_SANITIZE_OPTIONS "-fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/cmake/sanitize-ignore-tbb.txt"
        CACHE INTERNAL "")
    set_source_files_properties(src/VdbIo.cpp PROPERTIES COMPILE_OPTIONS "${EIGENPACK_OPENVDB_SANITIZE_OPTIONS}")
  endif()
endif()
if(EIGENPACK_HAVE_GDCM)
  target_link_libraries(eigenpack_renderer PRIVATE GDCM::gdcm)
  target_compile_definitions(eigenpack_renderer PUBLIC EIGENPACK_WITH_GDCM=1)
endif()
# The ray caster fuses exactly the multiply-adds RayCasterShared.h writes out (epFma), nothing the
# compiler would choose: its scalar reference and its vectorised loop then round alike, bit for bit.
set_source_files_properties(src/RayCaster.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
eigenpack_warnings(eigenpack_renderer)
