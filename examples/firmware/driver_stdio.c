/* The sensor driver of a host build of the firmware (sensor_driver.h): samples are CSV lines on
 * stdin, t_s then the nine raw readings (gyr, acc, mag; empty magnetometer fields: none on that
 * sample), after one header line; the console is stdout. The same firmware then runs on a PC,
 * on a recording, before it runs on the part. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sensor_driver.h"

bool sensor_init(void) {
  char header[1024];
  return fgets(header, sizeof header, stdin) != NULL;
}

bool sensor_read(sensor_sample* s) {
  char line[1024];
  double v[10];
  bool parsed[10] = {false};
  char* p = line;
  int n;
  if (!fgets(line, sizeof line, stdin)) return false;
  for (n = 0; n < 10 && p; ++n) {
    char* end = p;
    v[n] = strtod(p, &end);
    parsed[n] = end != p;
    p = strchr(end, ',');
    if (p) ++p;
  }
  for (n = 0; n < 7; ++n)
    if (!parsed[n]) return false; /* t, gyr and acc are needed: a malformed line ends the run */
  s->has_mag = parsed[7] && parsed[8] && parsed[9];
  for (n = 0; n < 3; ++n) {
    s->gyr[n] = (az_real)v[1 + n];
    s->acc[n] = (az_real)v[4 + n];
    s->mag[n] = s->has_mag ? (az_real)v[7 + n] : (az_real)0;
  }
  return true;
}

void console_write(const char* text) {
  fputs(text, stdout);
}
