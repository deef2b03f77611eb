find_package(GTest REQUIRED)
include(GoogleTest)

add_library(azimuth_test_support STATIC support/synthetic.cpp)
target_include_directories(azimuth_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(azimuth_test_support PUBLIC azimuth_sim azimuth_core)
target_compile_options(azimuth_test_support PRIVATE ${AZIMUTH_WARNINGS})

# One executable per kind of test; ctest labels them by kind.
function(azimuth_test kind)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*.cpp)
  add_executable(test_${kind} ${srcs})
  target_link_libraries(test_${kind} PRIVATE azimuth_test_support azimuth_paper azimuth_calib azimuth_sim azimuth_run azimuth_eval
                        azimuth_io azimuth_core nlohmann_json::nlohmann_json ZLIB::ZLIB GTest::gtest_main)
  target_compile_options(test_${kind} PRIVATE ${AZIMUTH_WARNINGS})
  target_compile_definitions(test_${kind} PRIVATE
    AZIMUTH_BROAD_DIR="${AZIMUTH_BROAD_DIR}"
    AZIMUTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AZIMUTH_CLI="$<TARGET_FILE:azimuth>")
  gtest_discover_tests(test_${kind} PROPERTIES LABELS ${kind} DISCOVERY_TIMEOUT 60)
endfunction()

azimuth_test(unit)
azimuth_test(property)
azimuth_test(scenario)
azimuth_test(realdata)
azimuth_test(cli)
azimuth_test(zoo)

# Heap-use check of the core's update: this executable compiles the core's instantiations itself
# with Eigen's runtime malloc guard, and wraps malloc/calloc/realloc and operator new to count
# every allocation made while a filter updates.
add_executable(test_no_alloc alloc/test_no_alloc.cpp ${PROJECT_SOURCE_DIR}/src/core/instantiate.cpp)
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

# The core for a Cortex-M4F with arm-none-eabi-g++, -fno-exceptions -fno-rtti (skipped when the
# cross compiler is absent).
add_test(NAME core_cortex_m4f
  COMMAND ${PROJECT_SOURCE_DIR}/embedded/build-cortex-m4f.sh ${CMAKE_CURRENT_BINARY_DIR}/cortex_m4f)
set_tests_properties(core_cortex_m4f PROPERTIES LABELS embedded SKIP_RETURN_CODE 77)

# Regenerates the bundled example recording (examples/synthetic_rotation.csv.gz).
add_executable(make_example support/make_example.cpp)
target_link_libraries(make_example PRIVATE azimuth_test_support ZLIB::ZLIB)
