# Cross-check of eigenpack's PSNR/SSIM against scikit-image on real images. Needs a python3 that
# imports skimage (Debian: python3-skimage); the first interpreter that does is used (override with
# -DEIGENPACK_SKIMAGE_PYTHON=...). Without one the test is skipped at configure time.
if(NOT EIGENPACK_SKIMAGE_PYTHON)
  find_program(EIGENPACK_PYTHON3_ON_PATH NAMES python3)
  foreach(candidate ${EIGENPACK_PYTHON3_ON_PATH} /usr/bin/python3)
    if(EXISTS ${candidate})
      execute_process(COMMAND ${candidate} -c "import skimage, scipy, numpy"
                      RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
      if(rc EQUAL 0)
        set(EIGENPACK_SKIMAGE_PYTHON ${candidate} CACHE FILEPATH "python3 with scikit-image")
        break()
      endif()
    endif()
  endforeach()
endif()
if(NOT EIGENPACK_SKIMAGE_PYTHON)
  message(STATUS "skimage.crosscheck skipped: no python3 with scikit-image, scipy and numpy")
  return()
endif()
message(STATUS "skimage.crosscheck uses ${EIGENPACK_SKIMAGE_PYTHON}")

add_executable(metrics_tool metrics_tool.cpp)
target_link_libraries(metrics_tool PRIVATE eigenpack_core)
eigenpack_warnings(metrics_tool)

add_test(NAME skimage.crosscheck
         COMMAND ${EIGENPACK_SKIMAGE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/crosscheck.py $<TARGET_FILE:metrics_tool>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# 77: the shared volumes' PNGs are absent.
set_tests_properties(skimage.crosscheck PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
