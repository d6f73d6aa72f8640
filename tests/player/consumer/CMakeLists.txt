# A stand-in for a game engine's build: uses only the player's C API and either
#  - vendors player/ as a subdirectory (-DEIGENPACK_PLAYER_DIR=<copy of player/>), or
#  - finds the installed package (-DEIGENPACK_PLAYER_PACKAGE=ON, CMAKE_PREFIX_PATH=<prefix>).
# No Eigen, nlohmann_json or core/ anywhere on its include path.
cmake_minimum_required(VERSION 3.20)
project(EigenpackPlayerConsumer LANGUAGES C CXX)

option(EIGENPACK_PLAYER_PACKAGE "Use find_package(EigenpackPlayer) instead of add_subdirectory" OFF)
if(EIGENPACK_PLAYER_PACKAGE)
  find_package(EigenpackPlayer 0.1 REQUIRED CONFIG)
else()
  add_subdirectory(${EIGENPACK_PLAYER_DIR} player)
endif()

# The header compiles as strict C89 (a separate object so the rest may be C99).
add_library(header_c89 OBJECT header_c89.c)
target_link_libraries(header_c89 PRIVATE Eigenpack::player)
target_compile_options(header_c89 PRIVATE -std=c89 -pedantic-errors -Wall -Wextra -Werror)

# Opens every golden pack and checks a stored view and a blended direction against the stored
# reference images.
add_executable(golden_check golden_check.c $<TARGET_OBJECTS:header_c89>)
set_target_properties(golden_check PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON LINKER_LANGUAGE CXX)
target_compile_options(golden_check PRIVATE -Wall -Wextra -Werror)
target_link_libraries(golden_check PRIVATE Eigenpack::player)

# What engines impose: no exceptions, no RTTI, in the consumer. The player library itself is
# built with exceptions; the C API catches everything at the boundary (docs/player.md).
add_executable(noexcept_consumer noexcept_consumer.cpp)
set_target_properties(noexcept_consumer PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_compile_options(noexcept_consumer PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Werror)
target_link_libraries(noexcept_consumer PRIVATE Eigenpack::player)
