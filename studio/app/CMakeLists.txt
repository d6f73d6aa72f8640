# eigenpack-studio: the ImGui editor (GLFW + OpenGL 3.3 core + Dear ImGui from libimgui-dev).
# One panel per file; the numerics it shows come from eigenpack_core / eigenpack_renderer.
file(GLOB EIGENPACK_STUDIO_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(eigenpack-studio ${EIGENPACK_STUDIO_SOURCES})
target_link_libraries(eigenpack-studio PRIVATE eigenpack_pipeline eigenpack_core_io
  PkgConfig::IMGUI glfw OpenGL::GL CLI11::CLI11 Threads::Threads)
target_compile_definitions(eigenpack-studio PRIVATE EIGENPACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
eigenpack_warnings(eigenpack-studio)
