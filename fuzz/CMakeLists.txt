# libFuzzer targets (clang only: -fsanitize=fuzzer), built with AddressSanitizer and UBSan when
# AZIMUTH_FUZZ=ON. scripts/fuzz.sh builds and runs them for a stated time each.
foreach(t csv calibration filters stream http)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
target_link_libraries(fuzz_csv PRIVATE azimuth_run azimuth_io)
target_link_libraries(fuzz_calibration PRIVATE azimuth_calib)
target_link_libraries(fuzz_filters PRIVATE azimuth_core)
find_package(Threads REQUIRED)
target_link_libraries(fuzz_stream PRIVATE azimuth_run azimuth_io Threads::Threads)
target_link_libraries(fuzz_http PRIVATE azimuth_live)
