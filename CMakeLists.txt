cmake_minimum_required(VERSION 3.20)
project(azimuth VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AZIMUTH_BUILD_TESTS "Build the tests" ON)
option(AZIMUTH_BUILD_BENCHMARKS "Build the Google Benchmark benchmarks" ON)
option(AZIMUTH_BUILD_APPS "Build the azimuth command-line tool" ON)
option(AZIMUTH_WERROR "Treat warnings as errors" ON)
option(AZIMUTH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AZIMUTH_FUZZ "Build the libFuzzer targets in fuzz/ (clang)" OFF)
option(AZIMUTH_PYTHON "Build the Python extension azimuth._core (pybind11) into build/python" OFF)
option(AZIMUTH_C_DOUBLE "Build the C API (libazimuth_c) in double: az_real is double (AZ_DOUBLE)" OFF)
# Firmware: only the heap-free core and its C API (cross-compiled with cmake/arm-none-eabi.cmake).
if(CMAKE_CROSSCOMPILING)
  set(azimuth_firmware_default ON)
else()
  set(azimuth_firmware_default OFF)
endif()
option(AZIMUTH_FIRMWARE_ONLY "Build only the core and the C API (no host libraries, tools or tests)"
  ${azimuth_firmware_default})
if(AZIMUTH_FUZZ)
  # Coverage instrumentation for libFuzzer in every library, not only in the fuzz targets.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(AZIMUTH_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the static libraries go into a shared module
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 NO_MODULE)
if(NOT TARGET Eigen3::Eigen)
  # A cross build may not search the host's packages: Eigen is headers only.
  find_path(AZIMUTH_EIGEN_INCLUDE Eigen/Core PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${AZIMUTH_EIGEN_INCLUDE})
endif()

set(AZIMUTH_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(AZIMUTH_WERROR)
  list(APPEND AZIMUTH_WARNINGS -Werror)
endif()
if(AZIMUTH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---------------------------------------------------------------------------
# azimuth::core — heap-free, exception-free, I/O-free: math, sensor models, filters.
# Header templates for float and double; the library holds their explicit instantiations and is
# compiled with -fno-exceptions -fno-rtti so any throw or typeid in the core fails the build.
set(AZIMUTH_CORE_SOURCES src/core/instantiate.cpp src/core/instantiate_paper.cpp
  src/core/instantiate_others.cpp)
# The firmware build compiles the core as the embedded tier does (embedded/build-cortex-m4f.sh).
set(AZIMUTH_FIRMWARE_DEFINITIONS EIGEN_NO_DEBUG EIGEN_DONT_VECTORIZE AZIMUTH_INLINE=inline
  EIGEN_UNROLLING_LIMIT=0 AZIMUTH_NO_PARAM_TEXT)
add_library(azimuth_core_objects OBJECT ${AZIMUTH_CORE_SOURCES})
target_include_directories(azimuth_core_objects PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(azimuth_core_objects PUBLIC Eigen3::Eigen)
target_compile_options(azimuth_core_objects PRIVATE ${AZIMUTH_WARNINGS} -fno-exceptions -fno-rtti)
if(AZIMUTH_FIRMWARE_ONLY)
  target_compile_definitions(azimuth_core_objects PUBLIC ${AZIMUTH_FIRMWARE_DEFINITIONS})
endif()
add_library(azimuth_core STATIC $<TARGET_OBJECTS:azimuth_core_objects>)
add_library(azimuth::core ALIAS azimuth_core)
set_target_properties(azimuth_core PROPERTIES EXPORT_NAME core OUTPUT_NAME azimuth_core)
target_include_directories(azimuth_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(azimuth_core PUBLIC Eigen3::Eigen)
target_compile_features(azimuth_core PUBLIC cxx_std_17)

# azimuth::c — the C API (include/azimuth/azimuth.h): one self-contained archive (the C layer and
# the core's objects) that a C program links with -lazimuth_c -lm; no heap, no exceptions.
add_library(azimuth_c STATIC src/capi/azimuth_c.cpp $<TARGET_OBJECTS:azimuth_core_objects>)
add_library(azimuth::c ALIAS azimuth_c)
set_target_properties(azimuth_c PROPERTIES EXPORT_NAME c OUTPUT_NAME azimuth_c)
target_include_directories(azimuth_c PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(azimuth_c PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(azimuth_c PRIVATE Eigen3::Eigen)
target_compile_options(azimuth_c PRIVATE ${AZIMUTH_WARNINGS} -fno-exceptions -fno-rtti)
if(AZIMUTH_FIRMWARE_ONLY)
  target_compile_definitions(azimuth_c PRIVATE ${AZIMUTH_FIRMWARE_DEFINITIONS})
endif()
set(AZIMUTH_C_CFLAGS "")
if(AZIMUTH_C_DOUBLE)
  target_compile_definitions(azimuth_c PUBLIC AZ_DOUBLE)
  set(AZIMUTH_C_CFLAGS "-DAZ_DOUBLE")
endif()
# The .pc file finds its prefix from where it lies (LIBDIR/pkgconfig): as many .. as that is deep.
file(RELATIVE_PATH AZIMUTH_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(cmake/azimuth.pc.in ${PROJECT_BINARY_DIR}/azimuth.pc @ONLY)
install(TARGETS azimuth_c ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/azimuth/azimuth.h include/azimuth/azimuth_params.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/azimuth)
install(FILES ${PROJECT_BINARY_DIR}/azimuth.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
if(AZIMUTH_FIRMWARE_ONLY)
  return()
endif()

# ---------------------------------------------------------------------------
# Host-side libraries: allocation and exceptions allowed.
function(azimuth_host_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(azimuth_${name} STATIC ${ARG_SOURCES})
  add_library(azimuth::${name} ALIAS azimuth_${name})
  set_target_properties(azimuth_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME azimuth_${name})
  target_include_directories(azimuth_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(azimuth_${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  target_compile_options(azimuth_${name} PRIVATE ${AZIMUTH_WARNINGS})
endfunction()

# Files of the tree (HTML, CSS, JS) compiled into a library as azimuth::assets::SYMBOL (a
# NUL-terminated char array), regenerated when the file changes.
function(azimuth_embed target symbol file)
  set(out ${PROJECT_BINARY_DIR}/embedded/${symbol}.cpp)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DIN=${PROJECT_SOURCE_DIR}/${file} -DOUT=${out} -DSYMBOL=${symbol}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
    DEPENDS ${PROJECT_SOURCE_DIR}/${file} ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
    COMMENT "Embedding ${file}" VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()

find_package(ZLIB REQUIRED)
find_package(nlohmann_json REQUIRED)
# azimuth::io — streaming CSV (gzip, stdin) and IMU recordings.
azimuth_host_library(io SOURCES src/io/csv.cpp src/io/imu_csv.cpp src/io/output.cpp src/io/units.cpp src/io/axes.cpp
  src/io/zip.cpp
  PUBLIC azimuth_core PRIVATE ZLIB::ZLIB)
# azimuth::run — filters chosen by name at run time, and streaming a recording through one.
azimuth_host_library(run SOURCES src/run/any_filter.cpp src/run/fuse.cpp src/run/offline.cpp src/run/unit_check.cpp
  src/run/sensor_files.cpp src/run/recording.cpp
  PUBLIC azimuth_core azimuth_io)
# azimuth::sim — simulator of the sensors and the 3-D rotation platform.
azimuth_host_library(sim SOURCES src/sim/simulator.cpp src/sim/zoo.cpp PUBLIC azimuth_core azimuth_io)
# azimuth::calib — calibration fits (magnetometer, accelerometer, gyroscope) and the JSON file.
azimuth_host_library(calib SOURCES src/calib/fits.cpp src/calib/calibration_file.cpp
  src/calib/session_csv.cpp src/calib/allan.cpp
  PUBLIC azimuth_core azimuth_io PRIVATE nlohmann_json::nlohmann_json)

# azimuth::eval — orientation error metrics (BROAD recipe), scoring, reports and SVG plots.
find_package(Threads REQUIRED)
azimuth_host_library(eval SOURCES src/eval/metrics.cpp src/eval/score.cpp src/eval/report.cpp src/eval/ablation.cpp
  src/eval/plot.cpp src/eval/html.cpp src/eval/noise_page.cpp PUBLIC azimuth_core azimuth_run
  azimuth_calib
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
azimuth_embed(azimuth_eval kReportCss src/eval/report.css)

# azimuth::live — streaming from a device, a socket or stdin; replay; the live page; live
# magnetometer calibration. The page is served with Debian's Boost.Beast on Asio (header-only).
find_package(Boost 1.74 REQUIRED)
azimuth_host_library(live SOURCES src/live/source.cpp src/live/stream.cpp src/live/replay.cpp src/live/server.cpp
  src/live/http.cpp src/live/page.cpp src/live/live_calibration.cpp
  PUBLIC azimuth_run azimuth_calib azimuth_io azimuth_core PRIVATE Boost::headers Threads::Threads)
azimuth_embed(azimuth_live kLiveHtml src/live/page/live.html)
azimuth_embed(azimuth_live kLiveCss src/live/page/live.css)
azimuth_embed(azimuth_live kLiveJs src/live/page/live.js)

# azimuth::paper — the reproduction of the paper's experiments (`azimuth paper`).
azimuth_host_library(paper SOURCES src/paper/paper.cpp
  PUBLIC azimuth_calib azimuth_sim azimuth_run azimuth_eval PRIVATE nlohmann_json::nlohmann_json)

# ---------------------------------------------------------------------------
if(AZIMUTH_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  add_executable(azimuth apps/azimuth.cpp apps/cli_common.cpp apps/c_header.cpp apps/cmd_fuse.cpp apps/cmd_live.cpp
    apps/cmd_calibrate.cpp apps/cmd_eval.cpp apps/cmd_tools.cpp)
  target_link_libraries(azimuth PRIVATE azimuth_live azimuth_paper azimuth_calib azimuth_sim azimuth_run azimuth_eval azimuth_io
    azimuth_core CLI11::CLI11)
  target_compile_options(azimuth PRIVATE ${AZIMUTH_WARNINGS})
  target_compile_definitions(azimuth PRIVATE AZIMUTH_VERSION="${PROJECT_VERSION}")
  install(TARGETS azimuth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# ---------------------------------------------------------------------------
install(TARGETS azimuth_core azimuth_io azimuth_run azimuth_eval azimuth_sim azimuth_calib azimuth_paper
  azimuth_live EXPORT azimuthTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/azimuth DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT azimuthTargets NAMESPACE azimuth:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/azimuth)
configure_package_config_file(cmake/azimuthConfig.cmake.in
  ${PROJECT_BINARY_DIR}/azimuthConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/azimuth)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/azimuthConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/azimuthConfig.cmake ${PROJECT_BINARY_DIR}/azimuthConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/azimuth)

# ---------------------------------------------------------------------------
set(AZIMUTH_BROAD_DIR "${PROJECT_SOURCE_DIR}/../shared/data/broad" CACHE PATH
  "Directory of the BROAD recordings (real-data tests and benchmarks skip when absent)")

if(AZIMUTH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AZIMUTH_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(AZIMUTH_FUZZ)
  add_subdirectory(fuzz)
endif()
if(AZIMUTH_PYTHON)
  # The package in build/python/azimuth: the extension and the pure-Python layer.
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(azimuth_python MODULE python/src/module.cpp)
  target_link_libraries(azimuth_python PRIVATE azimuth_calib azimuth_sim azimuth_eval azimuth_run
    azimuth_io azimuth_core)
  target_compile_options(azimuth_python PRIVATE ${AZIMUTH_WARNINGS})
  target_compile_definitions(azimuth_python PRIVATE AZIMUTH_VERSION="${PROJECT_VERSION}")
  set_target_properties(azimuth_python PROPERTIES OUTPUT_NAME _core
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/azimuth)
  # The pure-Python layer beside it, copied whenever a file changes.
  file(GLOB azimuth_py CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/azimuth/*)
  set(azimuth_py_copies)
  foreach(f ${azimuth_py})
    get_filename_component(n ${f} NAME)
    set(dst ${PROJECT_BINARY_DIR}/python/azimuth/${n})
    add_custom_command(OUTPUT ${dst} COMMAND ${CMAKE_COMMAND} -E copy ${f} ${dst} DEPENDS ${f})
    list(APPEND azimuth_py_copies ${dst})
  endforeach()
  add_custom_target(azimuth_python_files DEPENDS ${azimuth_py_copies})
  add_dependencies(azimuth_python azimuth_python_files)
endif()
