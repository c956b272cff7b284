cmake_minimum_required(VERSION 3.25)
project(turntable_bench VERSION 0.1.0 DESCRIPTION "Turntable alignment bench" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# -O2 with strict aliasing, as the alignment maths is checked (see docs/development.md).
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

if("$ENV{CI}" STREQUAL "true")
  set(werror_default ON)
else()
  set(werror_default OFF)
endif()
option(BENCH_WERROR "Treat compiler warnings as errors" ${werror_default})
option(BENCH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BENCH_BENCHMARKS "Build the benchmarks of tests/perf (and their smoke tests)" ON)
# The asan preset (clang): the code instrumented for libFuzzer too, and the harnesses of tests/fuzz
# built beside the tests, so one sanitizer build serves both (docs/development.md, "Fuzzing").
option(BENCH_FUZZ "Also build the libFuzzer harnesses of tests/fuzz (clang)" OFF)

# Every project target links this: warnings, strict aliasing, sanitizers.
add_library(bench_options INTERFACE)
target_compile_options(bench_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  -fstrict-aliasing -Wstrict-aliasing
  $<$<BOOL:${BENCH_WERROR}>:-Werror>)
if(BENCH_SANITIZE OR BENCH_FUZZ)
  target_compile_options(bench_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                 -fno-sanitize-recover=all)
  target_link_options(bench_options INTERFACE -fsanitize=address,undefined)
endif()
if(BENCH_FUZZ)
  # Coverage feedback in every library; only the harnesses link libFuzzer's main (the sanitizer
  # runtime answers the coverage callbacks in every other program).
  target_compile_options(bench_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Threads REQUIRED)
# Standalone Asio (libasio-dev) ships no CMake or pkg-config files: an interface target.
find_path(ASIO_INCLUDE_DIR asio.hpp REQUIRED)
add_library(asio INTERFACE)
target_include_directories(asio SYSTEM INTERFACE ${ASIO_INCLUDE_DIR})
# ASIO_DISABLE_STD_ALIGNED_ALLOC: Asio 1.22 picks its handler allocator by whether a standard
# header came first, and a mismatch between translation units is an ASan alloc-dealloc error.
target_compile_definitions(asio INTERFACE ASIO_STANDALONE ASIO_NO_DEPRECATED
                                          ASIO_DISABLE_STD_ALIGNED_ALLOC)
target_link_libraries(asio INTERFACE Threads::Threads)

add_subdirectory(alignment)
add_subdirectory(devices)
add_subdirectory(procedures)
add_subdirectory(reports)
add_subdirectory(bench)

# Install rules and the Debian package (docs/install.md).
add_subdirectory(configs)
enable_testing()
add_subdirectory(tests)
