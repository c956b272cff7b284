# Install rules and the Debian package (docs/install.md).
#
# The paths are those of the configured CMAKE_INSTALL_PREFIX (GNUInstallDirs): the unit's
# ExecStart and the config it names are written into it at configure time, so install with the
# prefix configured (cmake -DCMAKE_INSTALL_PREFIX=...), not another one given to cmake --install.
# Prefix /usr (the package's): /usr/bin, /etc/bench, /usr/share/doc/bench, /lib/systemd/system.
# Prefix /usr/local (the default): the same under /usr/local, whose lib/systemd/system systemd
# reads too.
set(CMAKE_INSTALL_DOCDIR share/doc/bench CACHE PATH "Documentation (DATAROOTDIR/doc/bench)")
include(GNUInstallDirs)
set(bench_confdir ${CMAKE_INSTALL_FULL_SYSCONFDIR}/bench)
set(BENCH_SYSTEMD_UNIT_DIR "" CACHE PATH
    "Where benchd.service goes (empty: /lib/systemd/system for the prefix /usr, else PREFIX/lib/systemd/system)")
if(BENCH_SYSTEMD_UNIT_DIR)
  set(unit_dir ${BENCH_SYSTEMD_UNIT_DIR})
elseif(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  # Debian 12 keeps packaged units in /lib (its /usr merge moved no package's files yet).
  set(unit_dir /lib/systemd/system)
else()
  set(unit_dir ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
endif()

install(TARGETS bench benchd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The configs: benchd's (benchd.yaml: the simulated bench, /var/lib/bench, /run/bench), the bench
# configs with their device profiles, the campaigns and the IMU's CAN database. Not the tree's
# benchd.devsim.yaml, whose data folder is the tree's out/.
set(installed_configs
    benchd.yaml bench.sim.yaml bench.devsim.yaml can/imu.dbc)
file(GLOB config_dirs_files RELATIVE ${PROJECT_SOURCE_DIR}/configs CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/configs/devices/*.yaml ${PROJECT_SOURCE_DIR}/configs/campaigns/*.yaml)
list(APPEND installed_configs ${config_dirs_files})
set(conffiles "")
foreach(config IN LISTS installed_configs)
  get_filename_component(subdir ${config} DIRECTORY)
  install(FILES ${PROJECT_SOURCE_DIR}/configs/${config} DESTINATION ${bench_confdir}/${subdir})
  string(APPEND conffiles "${bench_confdir}/${config}\n")
endforeach()

install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The unit: configs/benchd.service (valid as it is for the copy-by-hand install its header
# describes) with the installed paths and a header that says how it came.
set(unit_source ${PROJECT_SOURCE_DIR}/configs/benchd.service)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${unit_source})
file(READ ${unit_source} unit)
string(FIND "${unit}" "[Unit]" unit_start)
if(unit_start LESS 0)
  message(FATAL_ERROR "${unit_source}: no [Unit] section")
endif()
string(SUBSTRING "${unit}" ${unit_start} -1 unit)
foreach(pair
        "ExecStart=/usr/local/bin/benchd --config /etc/bench/benchd.yaml|ExecStart=${CMAKE_INSTALL_FULL_BINDIR}/benchd --config ${bench_confdir}/benchd.yaml"
        "Documentation=file:///usr/share/doc/bench/daemon.md|Documentation=file://${CMAKE_INSTALL_FULL_DOCDIR}/daemon.md")
  string(REPLACE "|" ";" pair "${pair}")
  list(GET pair 0 from)
  list(GET pair 1 to)
  string(FIND "${unit}" "${from}" at)
  if(at LESS 0)
    message(FATAL_ERROR "${unit_source}: no line '${from}' to install with its paths")
  endif()
  string(REPLACE "${from}" "${to}" unit "${unit}")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/benchd.service CONTENT
"# systemd unit for benchd, installed with bench (docs/install.md). Nothing starts it until:
#   systemctl enable --now benchd
# It runs the config ${bench_confdir}/benchd.yaml: the simulated bench as shipped
# (docs/daemon.md, \"systemd\", says how to point it at the lab's devices).
# Technicians in group `bench` use the control API:
#   usermod -aG bench TECHNICIAN; bench status --socket /run/bench/benchd.sock
${unit}" @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/benchd.service DESTINATION ${unit_dir})

# ---------------------------------------------------------------------------------------------
# The Debian package (scripts/package): CPack's DEB generator over the rules above.

# Debian's changelog, its latest entry this version's (a new version needs its entry first).
set(changelog ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog)
file(STRINGS ${changelog} changelog_head LIMIT_COUNT 1)
if(NOT changelog_head MATCHES "^bench \\(${PROJECT_VERSION}\\) ")
  message(FATAL_ERROR "${changelog}: its first entry is not version ${PROJECT_VERSION} "
                      "(the project's): add one")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${changelog})
# gzip -9n: what Debian's tools make (no name or time stamp in the header, so the same bytes).
execute_process(COMMAND gzip -9nc ${changelog} OUTPUT_FILE ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz
                RESULT_VARIABLE gzip_status)
if(NOT gzip_status EQUAL 0)
  message(FATAL_ERROR "gzip ${changelog}: ${gzip_status}")
endif()
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz debian/copyright
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES debian/lintian-overrides DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/lintian/overrides
        RENAME bench)

file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/conffiles CONTENT "${conffiles}")

set(BENCH_PACKAGE_MAINTAINER "Turntable alignment bench <bench@example.org>" CACHE STRING
    "The package's maintainer, NAME <ADDRESS>")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME bench)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT ${BENCH_PACKAGE_MAINTAINER})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "controller of a turntable alignment bench for SINS")
# Debian's extended description: lines of at most 80 characters.
string(CONCAT CPACK_PACKAGE_DESCRIPTION
       "Drives a three-axis turntable and a thermal chamber over Modbus, records an\n"
       "IMU over CAN, runs cold- and warm-start initial alignments of strapdown\n"
       "inertial navigation systems, fits the accelerometer temperature and slope-bias\n"
       "compensation, and reports heading accuracy. bench is the command line; benchd,\n"
       "the daemon of benchd.service, runs queued campaigns unattended. The shipped\n"
       "configuration runs the simulated bench.")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# The shared libraries' packages, from dpkg-shlibdeps; adduser for the postinst.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Chart.js is the one file bench web serves from the system (the console's plots).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, libjs-chart.js")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_BINARY_DIR}/conffiles ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)
# /etc/bench and /lib/systemd/system are outside the prefix: CPack installs into its staging
# folder through DESTDIR.
set(CPACK_SET_DESTDIR ON)
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/package)
set(CPACK_OUTPUT_CONFIG_FILE ${PROJECT_BINARY_DIR}/CPackConfig.cmake)
include(CPack)
