# eigenpack_core: the bake -- view sets, image sets, the cell grid, cell PCA, budgets and
# rate-distortion, quantisation, score encoding, the pack writer, metrics, estimates. No window,
# no GL, no image files. The format and the reader are the player's (core depends on player, never
# the reverse). Image files (EXR/PNG) and the codec baselines live in io/ so the CORE_ONLY build
# (GPU machine, no OpenCV/OpenEXR) still has the numerics; the backends are sub-targets that own
# their headers.
file(GLOB EIGENPACK_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(eigenpack_core ${EIGENPACK_CORE_SOURCES})
target_include_directories(eigenpack_core PUBLIC include)
target_link_libraries(eigenpack_core PUBLIC eigenpack_player Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
eigenpack_warnings(eigenpack_core)

if(NOT EIGENPACK_CORE_ONLY)
  add_subdirectory(io)
endif()
if(EIGENPACK_WITH_OPENCL AND TARGET OpenCL::OpenCL)
  add_subdirectory(opencl)
endif()
if(EIGENPACK_WITH_CUDA)
  add_subdirectory(cuda)
endif()
