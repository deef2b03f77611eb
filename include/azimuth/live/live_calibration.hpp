// `azimuth calibrate mag --live` (host side): the magnetometer calibrated while the user turns
// the sensor, its coverage and quality shown as they grow, the file written when they suffice.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "azimuth/calib/fits.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "azimuth/live/source.hpp"

namespace azimuth::live {

struct LiveCalibrationOptions {
  Source source;
  io::ImuCsvOptions input;  ///< columns (only mag_x..z are read) and units
  std::vector<std::string> header;
  calib::MagOptions fit;  ///< field_uT > 0: output in uT; 0: Earth-field units ("any")
  std::string output = "calibration.json";
  std::string serve;
  double min_coverage = 0.9;      ///< fraction of the 26 direction bins visited
  double max_norm_spread = 0.01;  ///< std of |h| / mean |h| after correction
  long min_samples = 300;
  double update_s = 0.5;  ///< how often the fit is recomputed and shown
};

struct LiveCalibrationSummary {
  long samples = 0;
  bool thresholds_reached = false;
  calib::MagCalibration result;
};

/// Collects magnetometer samples while the user turns the sensor, shows the coverage and the
/// fit's quality as they grow (on `log`, and on the page), and writes the ellipsoid calibration
/// when the thresholds are reached or the input ends or g_stop is set.
LiveCalibrationSummary runLiveMagCalibration(const LiveCalibrationOptions& o, std::FILE* log);

}  // namespace azimuth::live
