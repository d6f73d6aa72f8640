# The web player: the player library compiled to WebAssembly with emcc (one pack reader for every
# platform), a thin C binding (src/WebBinding.cpp) and a static page (index.html, js/, the shared
# shader from player/shaders/). Built into ${EIGENPACK_WEB_DIR}, a folder any static file server
# can serve; `eigenpack export-web` copies it next to a pack. Not a CMake toolchain switch: emcc
# is driven by custom commands so the native build and the wasm build live in one tree, and
# each source is its own command with a depfile, so a rebuild recompiles only what changed.
find_program(EIGENPACK_EMCC emcc)
if(EIGENPACK_EMCC)
  set(default_web ON)
else()
  set(default_web OFF)
endif()
option(EIGENPACK_WITH_WEB "Build the WebAssembly web player (needs emscripten's emcc)" ${default_web})
if(NOT EIGENPACK_WITH_WEB)
  return()
endif()
if(NOT EIGENPACK_EMCC)
  message(FATAL_ERROR "EIGENPACK_WITH_WEB is ON but emcc was not found (apt-get install emscripten)")
endif()

# Debian's emscripten 3.1.6 finds its JavaScript optimiser's acorn only through NODE_PATH.
set(EIGENPACK_EMSCRIPTEN_NODE_PATH "/usr/share/nodejs" CACHE PATH "NODE_PATH for emcc's JS optimiser (Debian: /usr/share/nodejs)")
set(EIGENPACK_WEB_DIR ${CMAKE_CURRENT_BINARY_DIR}/site CACHE INTERNAL "The built web player's folder")
set(obj_dir ${CMAKE_CURRENT_BINARY_DIR}/obj)
set(emcc ${CMAKE_COMMAND} -E env NODE_PATH=${EIGENPACK_EMSCRIPTEN_NODE_PATH} ${EIGENPACK_EMCC})

# The player library as the native build compiles it, less two files: CpuSimdReconstructor.cpp
# uses x86 intrinsics and a thread pool (the wasm module reconstructs with src/RuntimeReconstruct
# instead), and the C API (CApi.cpp) is built on it.
set(player_dir ${PROJECT_SOURCE_DIR}/player)
file(GLOB player_sources CONFIGURE_DEPENDS ${player_dir}/src/*.cpp)
list(REMOVE_ITEM player_sources ${player_dir}/src/CpuSimdReconstructor.cpp ${player_dir}/src/CApi.cpp)
file(GLOB binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(EXISTS ${player_dir}/src/GpuLayout.cpp)
  set(have_gpu_layout 1)
else()
  set(have_gpu_layout 0)
endif()

set(compile_flags -std=c++20 -O2 -fexceptions -Wall -Wextra -DEPW_HAVE_GPU_LAYOUT=${have_gpu_layout}
    -I${player_dir}/include -include ${CMAKE_CURRENT_SOURCE_DIR}/src/Libcxx13Compat.h)
if(EIGENPACK_WERROR)
  list(APPEND compile_flags -Werror)
endif()

set(objects)
foreach(src ${player_sources} ${binding_sources})
  get_filename_component(name ${src} NAME_WE)
  set(obj ${obj_dir}/${name}.o)
  add_custom_command(OUTPUT ${obj}
    COMMAND ${emcc} ${compile_flags} -MD -MF ${obj}.d -c ${src} -o ${obj}
    DEPENDS ${src} DEPFILE ${obj}.d
    COMMENT "emcc ${name}.cpp" VERBATIM)
  list(APPEND objects ${obj})
endforeach()

# -sENVIRONMENT=web: emscripten 3.1.6's Node loader fails on this machine's Node 20, and the
# module only runs in browsers. MODULARIZE + EXPORT_ES6: the page imports it as an ES module.
set(link_flags -O2 -fexceptions -sENVIRONMENT=web -sALLOW_MEMORY_GROWTH=1 -sMODULARIZE=1 -sEXPORT_ES6=1
    -sEXPORT_NAME=createEigenpackModule -sEXPORTED_FUNCTIONS=_malloc,_free
    -sEXPORTED_RUNTIME_METHODS=UTF8ToString,stringToUTF8,lengthBytesUTF8)
set(module_js ${EIGENPACK_WEB_DIR}/eigenpack_player.js)
add_custom_command(OUTPUT ${module_js} ${EIGENPACK_WEB_DIR}/eigenpack_player.wasm
  COMMAND ${CMAKE_COMMAND} -E make_directory ${EIGENPACK_WEB_DIR}
  COMMAND ${emcc} ${link_flags} ${objects} -o ${module_js}
  DEPENDS ${objects}
  COMMENT "emcc: linking the web player's WebAssembly module" VERBATIM)

# The page and its scripts, and the shared shader, copied beside the module.
file(GLOB_RECURSE page_files CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/index.html ${CMAKE_CURRENT_SOURCE_DIR}/*.css ${CMAKE_CURRENT_SOURCE_DIR}/js/*.js)
file(GLOB shader_files CONFIGURE_DEPENDS RELATIVE ${player_dir} ${player_dir}/shaders/*)
set(copied)
foreach(f ${page_files})
  add_custom_command(OUTPUT ${EIGENPACK_WEB_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${EIGENPACK_WEB_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f} VERBATIM)
  list(APPEND copied ${EIGENPACK_WEB_DIR}/${f})
endforeach()
foreach(f ${shader_files})
  add_custom_command(OUTPUT ${EIGENPACK_WEB_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${player_dir}/${f} ${EIGENPACK_WEB_DIR}/${f}
    DEPENDS ${player_dir}/${f} VERBATIM)
  list(APPEND copied ${EIGENPACK_WEB_DIR}/${f})
endforeach()

add_custom_target(eigenpack_web ALL DEPENDS ${module_js} ${copied})

# The CLI's export-web copies this folder; it learns where it is at compile time.
if(TARGET eigenpack)
  target_compile_definitions(eigenpack PRIVATE EIGENPACK_WEB_DIR="${EIGENPACK_WEB_DIR}")
endif()
