# eigenpack-studio: the ImGui editor (GLFW + OpenGL 3.3 core + Dear ImGui from libimgui-dev).
# One panel per file; the numerics it shows come from eigenpack_pipeline / eigenpack_core.
#
# eigenpack_studio_parts: the studio's non-GUI parts (no ImGui, no GL), a library of its own so
# that studio_tests links the same objects the editor runs instead of recompiling their sources.
set(EIGENPACK_STUDIO_PARTS Autosave.cpp RecentFiles.cpp BackgroundJobs.cpp RdBudget.cpp QualityChart.cpp
    CodecBaselineJob.cpp)
add_library(eigenpack_studio_parts ${EIGENPACK_STUDIO_PARTS})
target_include_directories(eigenpack_studio_parts PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(eigenpack_studio_parts PUBLIC eigenpack_pipeline eigenpack_core_io Threads::Threads)
eigenpack_warnings(eigenpack_studio_parts)

file(GLOB EIGENPACK_STUDIO_SOURCES CONFIGURE_DEPENDS *.cpp)
foreach(part ${EIGENPACK_STUDIO_PARTS})
  list(REMOVE_ITEM EIGENPACK_STUDIO_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${part})
endforeach()
add_executable(eigenpack-studio ${EIGENPACK_STUDIO_SOURCES})
# eigenpack_player_gl: the estimate panel measures the GL player's reconstruction on the studio's
# own context (EstimatePanel.cpp).
target_link_libraries(eigenpack-studio PRIVATE eigenpack_studio_parts eigenpack_pipeline eigenpack_core_io
  eigenpack_player_gl PkgConfig::IMGUI glfw OpenGL::GL CLI11::CLI11 Threads::Threads)
target_compile_definitions(eigenpack-studio PRIVATE EIGENPACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
eigenpack_warnings(eigenpack-studio)
