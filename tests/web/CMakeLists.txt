# The web player in headless Chromium (web_player_test.py): bake a tiny pack, export-web it, serve
# it on 127.0.0.1, compare the page's readPixels with the native CPU reference (web_reference).
# Skips (exit 77) when chromium or the WebAssembly build is missing.
add_executable(web_reference WebReference.cpp)
target_link_libraries(web_reference PRIVATE eigenpack_player)
eigenpack_warnings(web_reference)

find_program(EIGENPACK_CHROMIUM NAMES chromium chromium-browser)
find_package(Python3 COMPONENTS Interpreter)
if(TARGET eigenpack_web AND TARGET eigenpack AND Python3_Interpreter_FOUND)
  add_test(NAME web.player
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/web_player_test.py --cli $<TARGET_FILE:eigenpack>
                   --reference $<TARGET_FILE:web_reference> --web-dir ${EIGENPACK_WEB_DIR}
                   --chromium "${EIGENPACK_CHROMIUM}"
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
else()
  # No emcc (or no CLI): the test still exists, and says why it skips.
  add_test(NAME web.player COMMAND ${CMAKE_COMMAND} -E echo "web test: SKIP: web player not built (no emcc)")
  set_tests_properties(web.player PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP")
endif()
set_tests_properties(web.player PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 PROCESSORS 2)
