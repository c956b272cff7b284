# Pure maths on Eigen: no I/O, no clock, no logging (see README.md).
add_library(bench_alignment
  attitude.cpp
  coarse_alignment.cpp
  compensation.cpp
  earth.cpp
  error_theory.cpp
  fine_alignment.cpp
  strapdown.cpp)
add_library(bench::alignment ALIAS bench_alignment)
target_include_directories(bench_alignment PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_alignment PUBLIC Eigen3::Eigen PRIVATE bench_options)
# The ASan build is -O0, where Eigen's expression templates are not inlined and the filters run
# 10x slower: the maths is built at -O1 there (ASan still instruments it), which takes the
# alignment-heavy tests from minutes to seconds.
if(BENCH_SANITIZE)
  target_compile_options(bench_alignment PRIVATE -O1)
endif()
