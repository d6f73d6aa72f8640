# One test file per source file, named after it; one executable per library.
# Tests run from the repository root so ../shared/volumes resolves as in the docs.
function(eigenpack_test_suite name dir)
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources} support/TestSupport.cpp)
  target_include_directories(${name} PRIVATE support)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE EIGENPACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  eigenpack_warnings(${name})
  # The studio's headless tests drive the whole app (analysis on every core): ctest gives them both
  # cores instead of running another test beside them, which slowed the longest one 2.6x.
  set(properties "")
  if(name STREQUAL "studio_tests")
    set(properties PROPERTIES PROCESSORS 2)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60 ${properties})
endfunction()

eigenpack_test_suite(core_tests core eigenpack_core)
eigenpack_test_suite(renderer_tests renderer eigenpack_renderer)
# The volume-format tests write their own .vdb and DICOM files with the libraries' writers.
if(EIGENPACK_HAVE_OPENVDB)
  target_link_libraries(renderer_tests PRIVATE OpenVDB::openvdb)
endif()
if(EIGENPACK_HAVE_GDCM)
  target_link_libraries(renderer_tests PRIVATE GDCM::gdcm)
endif()
add_subdirectory(player_gl) # GPU player: texture plan (no GL) and, with the GUI, GL conformance
if(TARGET eigenpack_opencl)
  eigenpack_test_suite(opencl_tests opencl eigenpack_opencl)
endif()
if(NOT EIGENPACK_CORE_ONLY)
  eigenpack_test_suite(core_io_tests core_io eigenpack_core_io eigenpack_renderer)
  eigenpack_test_suite(studio_tests studio eigenpack_pipeline eigenpack_core_io)
  add_subdirectory(cli)
endif()

# Metrics cross-check against scikit-image (skips itself when python3 lacks skimage).
if(NOT EIGENPACK_CORE_ONLY)
  add_subdirectory(skimage)
endif()

# The studio's headless end-to-end tests (tests/studio) drive eigenpack-studio under xvfb-run;
# without either they skip themselves.
if(EIGENPACK_WITH_GUI AND NOT EIGENPACK_CORE_ONLY AND TARGET studio_tests AND TARGET eigenpack-studio)
  find_program(EIGENPACK_XVFB_RUN xvfb-run)
  if(EIGENPACK_XVFB_RUN)
    add_dependencies(studio_tests eigenpack-studio)
    target_compile_definitions(studio_tests PRIVATE EIGENPACK_STUDIO_EXE="$<TARGET_FILE:eigenpack-studio>"
                                                    EIGENPACK_XVFB_RUN="${EIGENPACK_XVFB_RUN}")
  endif()
  # The studio's non-GUI parts, unit-tested directly (StudioParts_test.cpp): the library the editor links.
  target_link_libraries(studio_tests PRIVATE eigenpack_studio_parts)
  target_compile_definitions(studio_tests PRIVATE EIGENPACK_STUDIO_PARTS)
endif()
add_subdirectory(player)

# The web player in headless Chromium (skips without chromium or emcc).
add_subdirectory(web)

# Formatting: every tracked C/C++/CUDA source as the pinned clang-format-14 formats it
# (scripts/check-format; `scripts/check-format --fix` formats the tree).
add_test(NAME hygiene.format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
