add_subdirectory(pipeline)
add_subdirectory(cli)
if(EIGENPACK_WITH_GUI)
  add_subdirectory(app)
  # The desktop player (GLFW, ImGui, stb): an application over the vendorable player/ library,
  # so it lives with the other executables, not in player/.
  add_subdirectory(player)
endif()
