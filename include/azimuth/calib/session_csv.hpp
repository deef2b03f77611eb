// Calibration sessions read from CSV (host side): the raw readings [LSB] in columns
// <sensor>_x, _y, _z and the session's annotations, as `azimuth simulate` writes them and a user's
// logger can: platform_yaw_deg, platform_pitch_deg, platform_roll_deg (the encoder angles of the
// held attitudes, magnetometer); position (the six-position label, accelerometer); rate_dps and
// axis (the rate table, gyroscope). Rows whose readings are not finite are skipped.
#pragma once

#include "azimuth/calib/fits.hpp"
#include "azimuth/io/csv.hpp"

namespace azimuth::calib {

/// Throws io::InputError naming the file for a missing mag_x..z column.
MagSession readMagSession(io::CsvReader& csv);
/// `has_positions` says whether the file has a 'position' column.
AccelSession readAccelSession(io::CsvReader& csv, bool* has_positions = nullptr);
/// Without rate_dps / axis columns the fit segments the session itself; one without the other
/// is an error.
GyroSession readGyroSession(io::CsvReader& csv);

}  // namespace azimuth::calib
