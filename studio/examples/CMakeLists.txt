# The minimal OpenGL example (here, not in player/: it opens its window with GLFW, and player/
# holds only what engines vendor): what an engine needs to play a pack (eigenpack_player_gl + a GL
# context). CI runs it headless on a golden pack (tests/player_gl).
add_executable(eigenpack_gl_example minimal_gl.cpp)
target_compile_definitions(eigenpack_gl_example PRIVATE GLFW_INCLUDE_NONE)
target_link_libraries(eigenpack_gl_example PRIVATE eigenpack_player_gl glfw OpenGL::GL)
eigenpack_warnings(eigenpack_gl_example)
