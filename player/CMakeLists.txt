# eigenpack_player: what a game engine vendors -- the pack format, the validating reader, score
# decoding, the runtime layout, CPU reconstruction (reference + SIMD), novel-view blending and the
# C API (eigenpack/player/eigenpack_player.h). C++20 standard library only (threads included);
# nothing else may be added here (tests/player checks the include closure and builds this
# directory alone, as a project of its own, and through its installed CMake package).
#
# Works two ways: as part of Eigenpack Studio (add_subdirectory from the top level) and alone,
# vendored into an engine (cmake -S player, or add_subdirectory(path/to/player) from any project).
cmake_minimum_required(VERSION 3.20)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(EigenpackPlayer VERSION 0.1.0 LANGUAGES CXX)
endif()

if(NOT CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
endif()
find_package(Threads REQUIRED)

file(GLOB EIGENPACK_PLAYER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(eigenpack_player ${EIGENPACK_PLAYER_SOURCES})
add_library(Eigenpack::player ALIAS eigenpack_player)
target_compile_features(eigenpack_player PUBLIC cxx_std_20)
target_include_directories(eigenpack_player PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                   $<INSTALL_INTERFACE:include>)
target_link_libraries(eigenpack_player PUBLIC Threads::Threads)
# The export name gives Eigenpack::player to find_package users too.
set_target_properties(eigenpack_player PROPERTIES EXPORT_NAME player POSITION_INDEPENDENT_CODE ON)
if(COMMAND eigenpack_warnings)
  eigenpack_warnings(eigenpack_player)
endif()

include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/EigenpackPlayerInstall.cmake)
