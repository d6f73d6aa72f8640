# eigenpack_player_gl_headless: a GL context without a window (EGL: NVIDIA's device platform,
# Mesa's surfaceless llvmpipe) for the GL benchmark and the conformance suite. Built where EGL is.
if(TARGET OpenGL::EGL)
  add_library(eigenpack_player_gl_headless src/GlHeadlessContext.cpp)
  target_include_directories(eigenpack_player_gl_headless PUBLIC include)
  target_link_libraries(eigenpack_player_gl_headless PUBLIC eigenpack_player_gl OpenGL::EGL)
  eigenpack_warnings(eigenpack_player_gl_headless)
endif()
