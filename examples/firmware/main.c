/* A firmware to start from: reads a 9-axis sensor through three driver functions
 * (sensor_driver.h), applies the calibration compiled in (calibration.h), runs Azimuth's default
 * filter at the sensor's fixed rate and prints one CSV line per sample: the calibrated readings
 * in the layout `azimuth stream` reads (t_s, gyr_x..z [rad/s], acc_x..z [m/s^2], mag_x..z [uT]),
 * then the orientation q_nb (Hamilton, scalar first, body to NED), the heading [deg] and the
 * status bits (docs/status.md). Plain C99; no heap.
 *
 * Build flags: -DSENSOR_RATE_HZ=100 (the part's output data rate), -DDECLINATION_DEG=0 (true
 * north). docs/embedded.md shows the build for a Cortex-M4F and the run under qemu. */
#include <stdint.h>
#include <stdio.h>

#include "azimuth/azimuth.h"
#include "calibration.h"
#include "sensor_driver.h"

#ifndef SENSOR_RATE_HZ
#define SENSOR_RATE_HZ 100.0
#endif
#ifndef DECLINATION_DEG
#define DECLINATION_DEG 0.0
#endif

/* The filter object: static, so that its 1.5 kB are not on the stack. */
static az_qkf filter;

static void print_sample(double t_s, const sensor_sample* s, const az_real q[4],
                         az_real heading_rad, uint32_t flags) {
  char line[320];
  const double nan = 0.0 / 0.0;
  const double m[3] = {s->has_mag ? s->mag[0] : nan, s->has_mag ? s->mag[1] : nan,
                       s->has_mag ? s->mag[2] : nan};
  snprintf(line, sizeof line,
           "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6f,%lu\n", t_s,
           (double)s->gyr[0], (double)s->gyr[1], (double)s->gyr[2], (double)s->acc[0],
           (double)s->acc[1], (double)s->acc[2], m[0], m[1], m[2], (double)q[0], (double)q[1],
           (double)q[2], (double)q[3], (double)heading_rad * 57.295779513082321,
           (unsigned long)flags);
  console_write(line);
}

int main(void) {
  const az_calibration calibration = AZ_CALIBRATION_INIT;
  az_qkf_params params = AZ_QKF_PARAMS_DEFAULT;
  const az_real dt = (az_real)(1.0 / SENSOR_RATE_HZ);
  unsigned long k = 0;
  sensor_sample s;
  az_error e;
  params.declination_deg = (az_real)DECLINATION_DEG;
  if (!sensor_init()) {
    console_write("# sensor_init: the sensor does not answer\n");
    return 1;
  }
  e = az_qkf_init(&filter, &params, (az_real)SENSOR_RATE_HZ);
  if (e != AZ_OK) {
    char line[160];
    const char* name = az_qkf_refused_param(&filter);
    snprintf(line, sizeof line, "# az_qkf_init: %s%s%s\n", az_error_text(e), name ? ": " : "",
             name ? name : "");
    console_write(line);
    return 1;
  }
  console_write(
      "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,q_nb_w,q_nb_x,q_nb_y,q_nb_z,"
      "heading_deg,status\n");
  while (sensor_read(&s)) {
    az_real q[4];
    uint32_t flags;
    az_real* mag = s.has_mag ? s.mag : NULL;
    az_calibration_apply(&calibration, s.gyr, s.acc, mag);
    flags = az_qkf_update(&filter, s.gyr, s.acc, mag, k == 0 ? (az_real)0 : dt);
    az_qkf_quaternion(&filter, q);
    print_sample((double)k / SENSOR_RATE_HZ, &s, q, az_qkf_heading(&filter), flags);
    ++k;
  }
  return 0;
}
