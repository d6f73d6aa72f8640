# The player's tests (issue 12 items 2, 5, 6 and the conformance suite):
#  player_tests       C API and golden packs; links eigenpack_player alone.
#  conformance_tests  every reconstruction backend in this build against the CPU reference, on the
#                     golden packs and synthetic ones (links core for SyntheticPack / PackWriter).
#  player.include_closure  every #include reachable from player/ is player/ or the standard library.
#  player.vendor      player/ copied alone into a fresh CMake project with the C consumer and the
#                     -fno-exceptions -fno-rtti consumer; both run on the golden packs.
#  player.package     `cmake --install --component player` into a temporary prefix, then the same
#                     consumer through find_package(EigenpackPlayer).
# Golden update mode: EIGENPACK_UPDATE_GOLDEN=1 ctest -R player_tests.GoldenPack (expectations) or
# tests/data/make-golden-packs.sh (the packs themselves, then the expectations).
set(EIGENPACK_PLAYER_TEST_DATA ${PROJECT_SOURCE_DIR}/tests/data)

add_executable(player_tests CApi_test.cpp GoldenPack_test.cpp PlayerPack_test.cpp GoldenPacks.cpp ../support/TestSupport.cpp)
target_include_directories(player_tests PRIVATE ../support)
target_link_libraries(player_tests PRIVATE eigenpack_player GTest::gtest_main)
target_compile_definitions(player_tests PRIVATE EIGENPACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
eigenpack_warnings(player_tests)
gtest_discover_tests(player_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60 TEST_PREFIX player.)

add_executable(conformance_tests Conformance_test.cpp ConformanceBackends.cpp GoldenPacks.cpp ../support/TestSupport.cpp)
target_include_directories(conformance_tests PRIVATE ../support)
target_link_libraries(conformance_tests PRIVATE eigenpack_core GTest::gtest_main)
target_compile_definitions(conformance_tests PRIVATE EIGENPACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET eigenpack_opencl)
  target_link_libraries(conformance_tests PRIVATE eigenpack_opencl)
  target_compile_definitions(conformance_tests PRIVATE EIGENPACK_HAVE_OPENCL=1)
endif()
if(TARGET eigenpack_player_gl_headless)
  target_link_libraries(conformance_tests PRIVATE eigenpack_player_gl_headless)
  target_compile_definitions(conformance_tests PRIVATE EIGENPACK_HAVE_GL_HEADLESS=1)
endif()
eigenpack_warnings(conformance_tests)
gtest_discover_tests(conformance_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     TEST_PREFIX conformance.)

add_test(NAME player.include_closure
         COMMAND ${CMAKE_COMMAND} -DPLAYER_DIR=${PROJECT_SOURCE_DIR}/player -DDOC=${PROJECT_SOURCE_DIR}/docs/player.md
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/IncludeClosure.cmake)

# Both builds use the compilers of this build, no build type (no optimisation: they check that the
# player builds and plays, not how fast) and their own scratch directory under this build.
set(EIGENPACK_CONSUMER_ARGS -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer -DDATA_DIR=${EIGENPACK_PLAYER_TEST_DATA}
    -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DGENERATOR=${CMAKE_GENERATOR})
add_test(NAME player.vendor
         COMMAND ${CMAKE_COMMAND} ${EIGENPACK_CONSUMER_ARGS} -DMODE=vendor -DPLAYER_DIR=${PROJECT_SOURCE_DIR}/player
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/vendor -P ${CMAKE_CURRENT_SOURCE_DIR}/ConsumerBuild.cmake)
add_test(NAME player.package
         COMMAND ${CMAKE_COMMAND} ${EIGENPACK_CONSUMER_ARGS} -DMODE=package -DSTUDIO_BUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package -P ${CMAKE_CURRENT_SOURCE_DIR}/ConsumerBuild.cmake)
set_tests_properties(player.vendor player.package PROPERTIES TIMEOUT 300)
