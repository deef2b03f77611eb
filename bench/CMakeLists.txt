find_package(benchmark REQUIRED)
add_executable(azimuth_bench bench_filters.cpp bench_calibration.cpp)
target_link_libraries(azimuth_bench PRIVATE azimuth_calib azimuth_sim azimuth_run azimuth_eval azimuth_io azimuth_core
                      benchmark::benchmark)
target_compile_options(azimuth_bench PRIVATE ${AZIMUTH_WARNINGS})
target_compile_definitions(azimuth_bench PRIVATE AZIMUTH_BROAD_DIR="${AZIMUTH_BROAD_DIR}")
