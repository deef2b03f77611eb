find_package(GTest REQUIRED)
include(GoogleTest)

add_library(azimuth_test_support STATIC support/synthetic.cpp)
target_include_directories(azimuth_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(azimuth_test_support PUBLIC azimuth_sim azimuth_core)
target_compile_options(azimuth_test_support PRIVATE ${AZIMUTH_WARNINGS})

# One executable per kind of test; ctest labels them by kind. Each links only what it uses, so
# that a change rebuilds and relinks only the tests that depend on it.
function(azimuth_test kind)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*.cpp)
  add_executable(test_${kind} ${srcs})
  target_link_libraries(test_${kind} PRIVATE ${ARGN} GTest::gtest_main)
  target_include_directories(test_${kind} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(test_${kind} PRIVATE ${AZIMUTH_WARNINGS})
  target_compile_definitions(test_${kind} PRIVATE
    AZIMUTH_BROAD_DIR="${AZIMUTH_BROAD_DIR}"
    AZIMUTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AZIMUTH_CLI="$<TARGET_FILE:azimuth>")
  gtest_discover_tests(test_${kind} PROPERTIES LABELS ${kind} DISCOVERY_TIMEOUT 60)
endfunction()

azimuth_test(unit azimuth_eval azimuth_run azimuth_io azimuth_core ZLIB::ZLIB)
azimuth_test(property azimuth_eval azimuth_core)
azimuth_test(scenario azimuth_test_support azimuth_calib azimuth_sim azimuth_eval azimuth_run azimuth_core)
azimuth_test(realdata azimuth_eval azimuth_run azimuth_io azimuth_core)
azimuth_test(cli azimuth_core nlohmann_json::nlohmann_json ZLIB::ZLIB)
azimuth_test(zoo azimuth_sim azimuth_eval azimuth_core)
add_dependencies(test_cli azimuth)
azimuth_test(live azimuth_live)
add_dependencies(test_live azimuth)
# The soak tier: one long test, run alone (RUN_SERIAL: it keeps a core busy); its size from
# AZIMUTH_SOAK_HOURS (scripts/test-soak.sh --hours H).
add_executable(test_soak soak/test_soak.cpp)
target_link_libraries(test_soak PRIVATE GTest::gtest_main)
target_include_directories(test_soak PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(test_soak PRIVATE ${AZIMUTH_WARNINGS})
target_compile_definitions(test_soak PRIVATE AZIMUTH_CLI="$<TARGET_FILE:azimuth>")
add_dependencies(test_soak azimuth)
add_test(NAME soak COMMAND test_soak)
set_tests_properties(soak PROPERTIES LABELS soak RUN_SERIAL TRUE TIMEOUT 3600)

# The C API: a C99 program that includes only azimuth/azimuth.h, linked by the C driver (no C++
# runtime), the firmware example built for the host, and their checks against the C++ API. Under
# the sanitizers the instrumented C++ library needs the sanitizers' C++ runtime (clang's
# -fsanitize=function handlers), which only the C++ driver links.
if(AZIMUTH_SANITIZE)
  set(azimuth_c99_linker CXX)
else()
  set(azimuth_c99_linker C)
endif()
function(azimuth_c99_program name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE azimuth_c m)
  set_target_properties(${name} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
    LINKER_LANGUAGE ${azimuth_c99_linker})
  target_compile_options(${name} PRIVATE -Wall -Wextra -pedantic -Werror)
endfunction()
azimuth_c99_program(capi_run capi/capi_run.c)
azimuth_c99_program(firmware_host ${PROJECT_SOURCE_DIR}/examples/firmware/main.c
  ${PROJECT_SOURCE_DIR}/examples/firmware/driver_stdio.c)
target_include_directories(firmware_host PRIVATE ${PROJECT_SOURCE_DIR}/examples/firmware
  ${PROJECT_SOURCE_DIR}/examples/firmware/default)
target_compile_definitions(firmware_host PRIVATE SENSOR_RATE_HZ=100)
azimuth_test(capi azimuth_c azimuth_calib)
target_compile_definitions(test_capi PRIVATE AZIMUTH_CAPI_RUN="$<TARGET_FILE:capi_run>"
  AZIMUTH_FIRMWARE_HOST="$<TARGET_FILE:firmware_host>" AZIMUTH_C_LIBRARY="$<TARGET_FILE:azimuth_c>")
add_dependencies(test_capi capi_run firmware_host azimuth)

# Heap-use check of the core's update: this executable compiles the core's instantiations itself
# with Eigen's runtime malloc guard, and wraps malloc/calloc/realloc and operator new to count
# every allocation made while a filter updates.
list(TRANSFORM AZIMUTH_CORE_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/ OUTPUT_VARIABLE core_sources)
add_executable(test_no_alloc alloc/test_no_alloc.cpp ${core_sources})
target_include_directories(test_no_alloc PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(test_no_alloc PRIVATE Eigen3::Eigen GTest::gtest_main)
target_compile_definitions(test_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# The replaced operator new uses malloc, so free() in operator delete is correct.
target_compile_options(test_no_alloc PRIVATE ${AZIMUTH_WARNINGS} -Wno-mismatched-new-delete)
if(NOT AZIMUTH_SANITIZE)
  target_link_options(test_no_alloc PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
  target_compile_definitions(test_no_alloc PRIVATE AZIMUTH_WRAP_MALLOC)
endif()
gtest_discover_tests(test_no_alloc PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# A consumer project built against the installed tree (find_package(azimuth)).
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer.cmake)
set_tests_properties(install_consumer PROPERTIES LABELS install)

# The core on a Cortex-M4F (code size, and a run under qemu against the host) is its own tier:
# scripts/test-embedded.sh, not a ctest test.

# Regenerates the bundled example recording (examples/synthetic_rotation.csv.gz).
add_executable(make_example support/make_example.cpp)
target_link_libraries(make_example PRIVATE azimuth_test_support ZLIB::ZLIB)

# Lint of the files that are not C++: the live page's script parses (node --check), when Node.js
# is installed; without it the test reports that it skipped.
find_program(AZIMUTH_NODE node)
add_test(NAME lint_live_page_script
  COMMAND sh -c "if [ ! -x \"$0\" ]; then echo 'node not found: skipped'; exit 77; fi; \"$0\" --check \"$1\""
          "${AZIMUTH_NODE}" ${PROJECT_SOURCE_DIR}/src/live/page/live.js)
set_tests_properties(lint_live_page_script PROPERTIES LABELS lint SKIP_RETURN_CODE 77)

# No function of the tree over 80 lines (generated files aside): scripts/function-lengths.py.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME lint_function_lengths
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/function-lengths.py --limit 80)
  set_tests_properties(lint_function_lengths PROPERTIES LABELS lint)
endif()
