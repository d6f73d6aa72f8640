# GPU player tests. GpuLayout_test needs no GL (a CPU emulation of the shader's addressing); the
# GL tests (Gl*_test.cpp, when eigenpack_player_gl is built) run under xvfb-run and skip (77)
# without it.
add_executable(player_layout_tests GpuLayout_test.cpp)
target_link_libraries(player_layout_tests PRIVATE eigenpack_core GTest::gtest_main)
eigenpack_warnings(player_layout_tests)
gtest_discover_tests(player_layout_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)

if(TARGET eigenpack_player_gl)
  add_executable(player_gl_tests GlReconstructor_test.cpp)
  target_link_libraries(player_gl_tests PRIVATE eigenpack_player_gl eigenpack_core glfw GTest::gtest_main)
  eigenpack_warnings(player_gl_tests)
  # One ctest entry running the whole suite under Xvfb; 77 (skip) when xvfb-run is missing.
  find_program(EIGENPACK_XVFB_RUN xvfb-run)
  if(EIGENPACK_XVFB_RUN)
    add_test(NAME player_gl_conformance
             COMMAND ${EIGENPACK_XVFB_RUN} -a -n 200 -f ${CMAKE_CURRENT_BINARY_DIR}/Xauthority-conformance -s "-screen 0 1280x800x24" $<TARGET_FILE:player_gl_tests>
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  else()
    add_test(NAME player_gl_conformance COMMAND ${CMAKE_COMMAND} -E echo "xvfb-run not found: skipped")
    set_tests_properties(player_gl_conformance PROPERTIES SKIP_REGULAR_EXPRESSION "skipped")
  endif()
  set_tests_properties(player_gl_conformance PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  # The minimal example, headless on a golden pack (77: no display).
  if(TARGET eigenpack_gl_example AND EIGENPACK_XVFB_RUN)
    add_test(NAME player_gl_example
             COMMAND ${EIGENPACK_XVFB_RUN} -a -n 300 -f ${CMAKE_CURRENT_BINARY_DIR}/Xauthority-example -s "-screen 0 1280x800x24" $<TARGET_FILE:eigenpack_gl_example>
                     ${PROJECT_SOURCE_DIR}/tests/data/golden-v3.epk --check --frames 5
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(player_gl_example PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
  endif()
endif()
