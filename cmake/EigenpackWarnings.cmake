# eigenpack_warnings(target): the project's warning set, errors in CI.
function(eigenpack_warnings target)
  # -Wno-maybe-uninitialized: GCC 12 reports false positives inside its own AVX-512 intrinsics
  # when Eigen is inlined with -march=native (avx512fintrin.h '__Y' may be used uninitialized).
  target_compile_options(${target} PRIVATE -Wall -Wextra $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  if(EIGENPACK_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
