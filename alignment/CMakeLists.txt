# Pure maths on Eigen: no I/O, no clock, no logging (see README.md).
add_library(bench_alignment
  allan.cpp
  attitude.cpp
  bias_figures.cpp
  coarse_alignment.cpp
  compensation.cpp
  cubic.cpp
  earth.cpp
  error_theory.cpp
  fine_alignment.cpp
  sensor_model.cpp
  strapdown.cpp
  warmup.cpp)
add_library(bench::alignment ALIAS bench_alignment)
target_include_directories(bench_alignment PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_alignment PUBLIC Eigen3::Eigen PRIVATE bench_options)
