// Calibration sessions (calib/fits.hpp) from simulated samples (sim/simulator.hpp): the raw
// readings with the annotations the simulator wrote (platform angles, table rate and axis,
// position name). The paper layer joins the two: neither the simulator nor the fits know the other.
#pragma once

#include <vector>

#include "azimuth/calib/fits.hpp"
#include "azimuth/sim/simulator.hpp"

namespace azimuth::paper {

/// The session of one sensor: `add(session, sample)` appends what that sensor's fit reads.
template <typename Session, typename Add>
Session collectSession(const std::vector<sim::Sample>& xs, Add add) {
  Session s;
  for (const auto& x : xs) add(s, x);
  return s;
}

inline calib::MagSession magSession(const std::vector<sim::Sample>& xs) {
  return collectSession<calib::MagSession>(xs, [](auto& m, const sim::Sample& x) {
    m.raw.push_back(x.mag_raw);
    m.platform_deg.push_back(x.platform_deg);
  });
}

inline calib::AccelSession accelSession(const std::vector<sim::Sample>& xs) {
  return collectSession<calib::AccelSession>(xs, [](auto& a, const sim::Sample& x) {
    a.raw.push_back(x.acc_raw);
    a.position.push_back(x.position);
  });
}

inline calib::GyroSession gyroSession(const std::vector<sim::Sample>& xs) {
  return collectSession<calib::GyroSession>(xs, [](auto& g, const sim::Sample& x) {
    g.raw.push_back(x.gyr_raw);
    g.rate_dps.push_back(x.rate_dps);
    g.axis.push_back(x.axis);
  });
}

}  // namespace azimuth::paper
