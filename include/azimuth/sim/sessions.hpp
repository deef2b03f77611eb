// Calibration sessions (calib/fits.hpp) from simulated samples: the raw readings with the
// session annotations the simulator wrote (platform angles, table rate and axis, position name).
#pragma once

#include <vector>

#include "azimuth/calib/fits.hpp"
#include "azimuth/sim/simulator.hpp"

namespace azimuth::sim {

inline calib::MagSession magSession(const std::vector<Sample>& xs) {
  calib::MagSession m;
  for (const auto& x : xs) {
    m.raw.push_back(x.mag_raw);
    m.platform_deg.push_back(x.platform_deg);
  }
  return m;
}

inline calib::AccelSession accelSession(const std::vector<Sample>& xs) {
  calib::AccelSession a;
  for (const auto& x : xs) {
    a.raw.push_back(x.acc_raw);
    a.position.push_back(x.position);
  }
  return a;
}

inline calib::GyroSession gyroSession(const std::vector<Sample>& xs) {
  calib::GyroSession g;
  for (const auto& x : xs) {
    g.raw.push_back(x.gyr_raw);
    g.rate_dps.push_back(x.rate_dps);
    g.axis.push_back(x.axis);
  }
  return g;
}

}  // namespace azimuth::sim
