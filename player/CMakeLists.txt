# eigenpack_player: what a game engine vendors -- the pack format, the validating reader, score
# decoding, the runtime layout, CPU reconstruction (reference + SIMD), novel-view blending and the
# C API. C++20 standard library only (threads included); nothing else may be added here
# (tests/player checks the include closure and builds this directory alone).
file(GLOB EIGENPACK_PLAYER_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(eigenpack_player ${EIGENPACK_PLAYER_SOURCES})
target_include_directories(eigenpack_player PUBLIC include)
target_link_libraries(eigenpack_player PUBLIC Threads::Threads)
eigenpack_warnings(eigenpack_player)
