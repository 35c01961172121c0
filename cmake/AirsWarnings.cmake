# One place for the project's warning flags.
function(airs_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 reports false positives inside its own AVX-512 intrinsics when
    # Eigen's vectorised kernels are inlined (avx512fintrin.h '__Y').
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
endfunction()
