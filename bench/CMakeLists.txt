# The command-line tool `bench` and the daemon `benchd`: the composition root. Their parts are
# libraries too, so that tests run a campaign on the same assembled bench.
find_package(spdlog REQUIRED)

# The version (bench/version.hpp): the source commit is read at every build and the source
# rewritten only when it changed (bench/version.cmake), so a new commit needs no reconfigure.
find_package(Git QUIET)
set(bench_version_cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_custom_target(bench_version_source
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DGIT_EXECUTABLE=${GIT_EXECUTABLE}
          -DPROJECT_VERSION=${PROJECT_VERSION}
          -DTEMPLATE=${CMAKE_CURRENT_SOURCE_DIR}/version.cpp.in -DOUTPUT=${bench_version_cpp}
          -P ${PROJECT_SOURCE_DIR}/bench/version.cmake
  BYPRODUCTS ${bench_version_cpp}
  COMMENT "Reading the source commit"
  VERBATIM)
add_library(bench_version STATIC ${bench_version_cpp})
add_dependencies(bench_version bench_version_source)
target_include_directories(bench_version PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_version PRIVATE bench_options)

add_library(bench_cli STATIC align_command.cpp allan_command.cpp bench_devices.cpp bench_setup.cpp
                             campaign_session.cpp coefficients_command.cpp
                             daemon_commands.cpp devsim_command.cpp realign_command.cpp
                             recordings.cpp report_command.cpp run_command.cpp sim_imu_command.cpp
                             daemon/api_client.cpp)
add_library(bench::cli ALIAS bench_cli)
target_include_directories(bench_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_cli PUBLIC bench::alignment bench::devices bench::procedures
                                       bench::reports bench_version CLI11::CLI11
                                       nlohmann_json::nlohmann_json
                                PRIVATE bench_options)


# benchd: the daemon's services (docs/daemon.md).
add_library(bench_daemon STATIC daemon/api_server.cpp daemon/campaign_worker.cpp
                                daemon/control_api.cpp daemon/daemon_config.cpp daemon/queue.cpp
                                daemon/daemon_log.cpp daemon/notifier.cpp)
target_link_libraries(bench_daemon PUBLIC bench::cli spdlog::spdlog PRIVATE bench_options)

add_executable(benchd daemon/benchd_main.cpp)
target_link_libraries(benchd PRIVATE bench_daemon bench_options)

# bench web: the technician's web console (docs/web-console.md), a client of benchd's API. Its
# page, script and style are built into the program; Chart.js comes from Debian's libjs-chart.js.
# Debian's civetweb CMake package names its server program (package civetweb), which the library
# does not need, and fails without it: the library and header are found directly instead.
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
add_library(civetweb::civetweb UNKNOWN IMPORTED)
set_target_properties(civetweb::civetweb PROPERTIES IMPORTED_LOCATION ${CIVETWEB_LIBRARY}
                                                    INTERFACE_INCLUDE_DIRECTORIES ${CIVETWEB_INCLUDE_DIR})
set(web_asset_files web/assets/index.html web/assets/console.js web/assets/console.css)
set(web_assets "/=${CMAKE_CURRENT_SOURCE_DIR}/web/assets/index.html"
               "/assets/console.js=${CMAKE_CURRENT_SOURCE_DIR}/web/assets/console.js"
               "/assets/console.css=${CMAKE_CURRENT_SOURCE_DIR}/web/assets/console.css")
set(web_assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(OUTPUT ${web_assets_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${web_assets_cpp} "-DASSETS=${web_assets}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed_assets.cmake
  DEPENDS ${web_asset_files} web/embed_assets.cmake
  COMMENT "Building the web console's page into bench web"
  VERBATIM)
add_custom_target(bench_web_assets DEPENDS ${web_assets_cpp})  # for scripts/lint
find_package(OpenSSL REQUIRED)
add_library(bench_web STATIC web/web_config.cpp web/bench_monitor.cpp web/web_server.cpp
                             web/front.cpp web/token_file.cpp web/web_command.cpp ${web_assets_cpp})
target_link_libraries(bench_web PUBLIC bench_daemon civetweb::civetweb OpenSSL::SSL
                                PRIVATE bench_options)

add_executable(bench main.cpp)
target_link_libraries(bench PRIVATE bench::cli bench_web bench_options)

# The sanitizer build compiles this layer at -O0 (the libraries stay at -O1): it parses options
# and joins the libraries up, its run time is nothing beside theirs in every test, and at -O1
# its CLI11-heavy sources took 35 % longer to compile, a fifth of that build.
if(BENCH_SANITIZE)
  foreach(target bench_cli bench bench_daemon benchd bench_web)
    target_compile_options(${target} PRIVATE -O0)
  endforeach()
endif()
