# cmake -DMODE=vendor|package ... -P ConsumerBuild.cmake: builds tests/player/consumer against the
# player and runs it on the golden packs (tests/player/CMakeLists.txt passes the arguments).
#  vendor:  PLAYER_DIR is copied ALONE into WORK_DIR (so nothing outside player/ can be reached by
#           a relative include) and added as a subdirectory of the consumer.
#  package: `cmake --install STUDIO_BUILD_DIR --component player` into WORK_DIR/prefix, then the
#           consumer finds it with find_package(EigenpackPlayer).
cmake_minimum_required(VERSION 3.20)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  if(NOT rc EQUAL 0)
    list(JOIN ARGN " " command)
    message(FATAL_ERROR "failed (${rc}): ${command}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(configure ${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${WORK_DIR}/build -G ${GENERATOR}
    -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
if(MODE STREQUAL "vendor")
  # What docs/player.md tells an engine to copy: the library's CMake files, headers and sources
  # (not player/gl, desktop, web: other targets).
  foreach(part CMakeLists.txt cmake include src)
    file(COPY ${PLAYER_DIR}/${part} DESTINATION ${WORK_DIR}/player)
  endforeach()
  run(${configure} -DEIGENPACK_PLAYER_DIR=${WORK_DIR}/player)
elseif(MODE STREQUAL "package")
  run(${CMAKE_COMMAND} --install ${STUDIO_BUILD_DIR} --component player --prefix ${WORK_DIR}/prefix)
  if(EXISTS ${WORK_DIR}/prefix/include/eigenpack/core OR EXISTS ${WORK_DIR}/prefix/include/Eigen)
    message(FATAL_ERROR "the player component installed more than the player")
  endif()
  run(${configure} -DEIGENPACK_PLAYER_PACKAGE=ON -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
else()
  message(FATAL_ERROR "MODE must be vendor or package")
endif()
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/golden_check ${DATA_DIR})
run(${WORK_DIR}/build/noexcept_consumer ${DATA_DIR}/golden-v3.epk)
