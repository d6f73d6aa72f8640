add_subdirectory(cli)
if(EIGENPACK_WITH_GUI)
  add_subdirectory(app)
endif()
