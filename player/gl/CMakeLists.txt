# eigenpack_player_gl: the GL half of the GPU player -- textures from GpuLayout, the reconstruction
# pass (fragment, or compute on GL 4.3), the camera-facing quad, a ground grid, timer queries.
# Depends on eigenpack_player and OpenGL only (no window library: the caller owns the context).
# The shader source (player/shaders/*.glsl) is embedded at build time, so nothing is read at run time.
set(EIGENPACK_SHADER_SOURCES ${PROJECT_SOURCE_DIR}/player/shaders/reconstruct.glsl)
set(EIGENPACK_SHADER_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/eigenpack/player/gl/EmbeddedShaders.h)
add_custom_command(
  OUTPUT ${EIGENPACK_SHADER_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUT=${EIGENPACK_SHADER_HEADER} "-DSOURCES=${EIGENPACK_SHADER_SOURCES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/EmbedShaders.cmake
  DEPENDS ${EIGENPACK_SHADER_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/EmbedShaders.cmake
  COMMENT "Embedding GLSL sources")

file(GLOB EIGENPACK_PLAYER_GL_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(eigenpack_player_gl ${EIGENPACK_PLAYER_GL_SOURCES} ${EIGENPACK_SHADER_HEADER})
target_include_directories(eigenpack_player_gl PUBLIC include PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(eigenpack_player_gl PUBLIC eigenpack_player OpenGL::GL)
eigenpack_warnings(eigenpack_player_gl)
add_subdirectory(headless)
add_subdirectory(tools)
