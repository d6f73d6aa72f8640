# eigenpack_warnings(target): the project's warning set, errors in CI.
function(eigenpack_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  if(EIGENPACK_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
