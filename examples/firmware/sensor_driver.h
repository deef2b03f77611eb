/* The three functions a firmware fills in for its sensor and its serial port (examples/firmware).
 * driver_replay.c implements them with recorded readings and semihosting (qemu, the embedded
 * tier); driver_stdio.c with CSV lines on stdin and stdout (a host build of the same firmware). */
#ifndef AZIMUTH_EXAMPLE_SENSOR_DRIVER_H
#define AZIMUTH_EXAMPLE_SENSOR_DRIVER_H

#include <stdbool.h>

#include "azimuth/azimuth.h"

/* One 9-axis sample as the part delivers it: raw readings [LSB] of its own axes, which the
 * calibration (calibration.h) maps to gyr_b [rad/s], acc_b [m/s^2] and mag_b [uT]. */
typedef struct sensor_sample {
  az_real gyr[3];
  az_real acc[3];
  az_real mag[3];
  bool has_mag; /* false on samples the (slower) magnetometer did not deliver */
} sensor_sample;

/* Wakes the part up and configures it for SENSOR_RATE_HZ; false when it does not answer. */
bool sensor_init(void);
/* Waits for the next sample (data-ready) and reads it; false when there will be none (a
 * recording's end, a dead bus). */
bool sensor_read(sensor_sample* s);
/* Writes a NUL-terminated text to the serial port (or the debugger's console). */
void console_write(const char* text);

#endif
