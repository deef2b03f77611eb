# Installs the build tree into a scratch prefix, then configures and builds a tiny consumer
# that uses find_package(azimuth) and links azimuth::core, and one that links azimuth::live.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
# The command line as scripts/install.sh leaves it: PREFIX/bin/azimuth runs from there.
execute_process(COMMAND ${WORK_DIR}/prefix/bin/azimuth --version RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(rc OR NOT out MATCHES "^azimuth ")
  message(FATAL_ERROR "the installed azimuth does not run: ${rc} ${out}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/install/consumer -B ${WORK_DIR}/build
                -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer configure failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer build failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "consumer said: ${out}")
if(rc)
  message(FATAL_ERROR "consumer run failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer_live RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "consumer_live said: ${out}")
if(rc)
  message(FATAL_ERROR "consumer_live run failed: ${rc}")
endif()
# The C API as a C program finds it: pkg-config --cflags --libs azimuth, the C driver, C99.
execute_process(COMMAND sh -c
  "PKG_CONFIG_PATH=${WORK_DIR}/prefix/lib/pkgconfig cc -std=c99 -Wall -Wextra -pedantic -Werror ${SOURCE_DIR}/tests/capi/capi_run.c $(PKG_CONFIG_PATH=${WORK_DIR}/prefix/lib/pkgconfig pkg-config --cflags --libs azimuth) -o ${WORK_DIR}/capi_run && gzip -dc ${SOURCE_DIR}/examples/synthetic_rotation.csv.gz | ${WORK_DIR}/capi_run | tail -n 1"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "C consumer (pkg-config azimuth) said: ${out}")
if(rc OR NOT out MATCHES "^[0-9]+ [0-9a-f]+ [0-9a-f]+ [0-9a-f]+ [0-9a-f]+")
  message(FATAL_ERROR "the C consumer failed: ${rc} ${err}")
endif()
