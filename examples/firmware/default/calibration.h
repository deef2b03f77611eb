/* The sensor's calibration, found through the include path (-I default/). This one applies none
 * (raw readings already in SI units): put your sensor's in a directory that comes first on the
 * include path, written by
 *   azimuth calibrate export cal.json --format c-header -o calibration.h
 * from the calibration file that `azimuth calibrate` fitted (docs/calibration.md). */
#ifndef AZIMUTH_CALIBRATION_H
#define AZIMUTH_CALIBRATION_H

#include "azimuth/azimuth.h"

#define AZ_CALIBRATION_INIT                        \
  {                                                \
    false, false, false, {{0}, {0}}, {{0}, {0}}, { \
      {0}, {                                       \
        0                                          \
      }                                            \
    }                                              \
  }

#endif
