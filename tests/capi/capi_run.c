/* A C99 program that includes only azimuth/azimuth.h: runs the default filter through the C API on
 * a recording on stdin (the BROAD layout: t_s, gyr_x..z [rad/s], acc_x..z [m/s^2], mag_x..z, other
 * columns ignored; dt from the time stamps) and prints, per row, the status bits and the bits of
 * the float quaternion (hex), so that tests/capi/test_capi.cpp can compare it with the C++ API bit
 * for bit. Built with -std=c99 -Wall -Wextra -pedantic -Werror.
 *   capi_run [SPLIT_ROW]  with SPLIT_ROW, the filter is saved before that row and the run goes on
 *                         in a second object restored from the blob. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "azimuth/azimuth.h"

static unsigned long bits(az_real v) {
  unsigned long u = 0;
  unsigned char b[sizeof(az_real)];
  size_t i;
  memcpy(b, &v, sizeof b);
  for (i = sizeof b; i-- > 0;) u = (u << 8) | b[i];
  return u;
}

static az_qkf filters[2];
static unsigned char blob[AZ_QKF_STATE_SIZE];

int main(int argc, char** argv) {
  const long split = argc > 1 ? atol(argv[1]) : -1;
  char line[4096];
  double t_prev = 0;
  long row = 0;
  int current = 0;
  az_error e = az_qkf_init(&filters[0], NULL, 0);
  if (e != AZ_OK) {
    fprintf(stderr, "capi_run: az_qkf_init: %s\n", az_error_text(e));
    return 1;
  }
  if (!fgets(line, sizeof line, stdin)) return 1; /* the header */
  while (fgets(line, sizeof line, stdin)) {
    double v[10];
    az_real gyr[3], acc[3], mag[3], q[4];
    char* p = line;
    int i;
    uint32_t flags;
    for (i = 0; i < 10; ++i) {
      v[i] = strtod(p, &p);
      if (*p == ',') ++p;
    }
    for (i = 0; i < 3; ++i) {
      gyr[i] = (az_real)v[1 + i];
      acc[i] = (az_real)v[4 + i];
      mag[i] = (az_real)v[7 + i];
    }
    if (row == split) {
      e = az_qkf_save(&filters[current], blob, sizeof blob);
      if (e == AZ_OK) e = az_qkf_restore(&filters[1 - current], blob, sizeof blob);
      if (e != AZ_OK) {
        fprintf(stderr, "capi_run: save/restore: %s\n", az_error_text(e));
        return 1;
      }
      memset(&filters[current], 0, sizeof filters[current]);
      current = 1 - current;
    }
    flags =
        az_qkf_update(&filters[current], gyr, acc, mag, row == 0 ? 0 : (az_real)(v[0] - t_prev));
    az_qkf_quaternion(&filters[current], q);
    printf("%lu %lx %lx %lx %lx\n", (unsigned long)flags, bits(q[0]), bits(q[1]), bits(q[2]),
           bits(q[3]));
    t_prev = v[0];
    ++row;
  }
  return 0;
}
