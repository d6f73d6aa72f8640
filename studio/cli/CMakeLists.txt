# The `eigenpack` command: thin sub-commands over core + renderer.
file(GLOB EIGENPACK_CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(eigenpack ${EIGENPACK_CLI_SOURCES})
target_link_libraries(eigenpack PRIVATE eigenpack_renderer eigenpack_core_io CLI11::CLI11)
eigenpack_warnings(eigenpack)
if(TARGET eigenpack_opencl)
  target_link_libraries(eigenpack PRIVATE eigenpack_opencl)
  target_compile_definitions(eigenpack PRIVATE EIGENPACK_HAVE_OPENCL)
endif()
