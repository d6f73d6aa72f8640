# cmake -DPLAYER_DIR=<repo>/player -DDOC=<repo>/docs/player.md -P IncludeClosure.cmake
#
# The player's include closure: every #include reachable from the files under player/include and
# player/src. Fails when
#  - a quoted include does not resolve inside player/include (or next to the including file), or
#  - an angle-bracket include is not a C++ standard library header or one of the compiler's x86
#    intrinsics headers (immintrin.h: the SIMD kernels' target-attribute intrinsics ship with the
#    compiler, not with a library), or
#  - the headers from outside player/ differ from the list in docs/player.md (between the
#    include-closure markers), so the documented list cannot go stale. The message prints the list
#    to paste. (Files inside player/ may come and go freely; they are printed, not compared.)
# The player/gl subdirectory (the OpenGL player, its own target) is not part of eigenpack_player.
cmake_minimum_required(VERSION 3.20)

set(kStandardHeaders
    algorithm any array atomic barrier bit bitset cassert cctype cerrno cfloat charconv chrono cinttypes climits
    clocale cmath codecvt compare complex concepts condition_variable coroutine csetjmp csignal cstdarg cstddef
    cstdint cstdio cstdlib cstring ctime cuchar cwchar cwctype deque exception execution expected filesystem
    format forward_list fstream functional future initializer_list iomanip ios iosfwd iostream istream iterator
    latch limits list locale map memory memory_resource mutex new numbers numeric optional ostream queue random
    ranges ratio regex scoped_allocator semaphore set shared_mutex source_location span sstream stack stdexcept
    stop_token streambuf string string_view syncstream system_error thread tuple type_traits typeindex typeinfo
    unordered_map unordered_set utility valarray variant vector version
    # C headers a C89 consumer of eigenpack_player.h sees
    stddef.h)
set(kCompilerHeaders immintrin.h)

file(GLOB_RECURSE roots RELATIVE ${PLAYER_DIR} ${PLAYER_DIR}/include/*.h ${PLAYER_DIR}/src/*.h ${PLAYER_DIR}/src/*.cpp)
list(FILTER roots EXCLUDE REGEX "^(include/eigenpack/player/gl|src/gl|gl)/")
set(queue ${roots})
set(seen "")
set(closure "")
set(problems "")
while(queue)
  list(POP_FRONT queue file)
  if(file IN_LIST seen)
    continue()
  endif()
  list(APPEND seen ${file})
  file(STRINGS ${PLAYER_DIR}/${file} lines REGEX "^[ \t]*#[ \t]*include")
  get_filename_component(dir ${file} DIRECTORY)
  foreach(line IN LISTS lines)
    if(line MATCHES "#[ \t]*include[ \t]*\"([^\"]+)\"")
      set(name ${CMAKE_MATCH_1})
      if(EXISTS ${PLAYER_DIR}/include/${name})
        list(APPEND queue include/${name})
        list(APPEND closure "player/include/${name}")
      elseif(EXISTS ${PLAYER_DIR}/${dir}/${name})
        list(APPEND queue ${dir}/${name})
        list(APPEND closure "player/${dir}/${name}")
      else()
        list(APPEND problems "player/${file}: \"${name}\" is not inside player/")
      endif()
    elseif(line MATCHES "#[ \t]*include[ \t]*<([^>]+)>")
      set(name ${CMAKE_MATCH_1})
      if(name IN_LIST kStandardHeaders OR name IN_LIST kCompilerHeaders)
        list(APPEND closure "<${name}>")
      else()
        list(APPEND problems "player/${file}: <${name}> is neither the C++ standard library nor ${kCompilerHeaders}")
      endif()
    endif()
  endforeach()
endwhile()
foreach(root IN LISTS roots)
  list(APPEND closure "player/${root}")
endforeach()
list(REMOVE_DUPLICATES closure)
list(SORT closure)
set(external ${closure})
list(FILTER external INCLUDE REGEX "^<")
list(JOIN external "\n" listing)
list(JOIN closure "\n  " everything)
message(STATUS "player include closure:\n  ${everything}")

if(problems)
  list(JOIN problems "\n  " text)
  message(FATAL_ERROR "the player's include closure leaves player/ and the standard library:\n  ${text}")
endif()

if(DOC)
  file(READ ${DOC} doc)
  if(NOT doc MATCHES "<!-- include-closure:begin -->\n```\n(.*)\n```\n<!-- include-closure:end -->")
    message(FATAL_ERROR "${DOC}: no include-closure block (<!-- include-closure:begin --> ... end)")
  endif()
  if(NOT CMAKE_MATCH_1 STREQUAL listing)
    message(FATAL_ERROR "${DOC}: the include-closure list is stale; it should read:\n${listing}")
  endif()
endif()
list(LENGTH closure count)
list(LENGTH external outside)
message(STATUS "${count} entries, ${outside} of them outside player/: all standard library or compiler headers")
