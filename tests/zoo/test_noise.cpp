// calibrate noise on the zoo's sensors (issue 27.4): each member's sensor lying still for 300 s
// (sim::atRest) through calib::calibrateNoise gives back the white-noise densities the member was
// drawn with, within 10 %. What the sensor really puts out is its noise and its quantisation
// (white, lsb^2 / 12 per sample: sim::zooLsb), so that is the density expected.
#include <gtest/gtest.h>

#include <cmath>

#include "azimuth/calib/allan.hpp"
#include "azimuth/sim/zoo.hpp"

using namespace azimuth;

namespace {
double rmsWhite(const calib::NoiseCalibration& c, const char* sensor) {
  double s = 0;
  int n = 0;
  for (const auto& a : c.axes)
    if (a.sensor == sensor) s += a.fit.white * a.fit.white, ++n;
  return std::sqrt(s / n);
}
double withQuantisation(double density, double lsb, double rate_hz) {
  return std::sqrt(density * density + lsb * lsb / 12 / rate_hz);
}
}  // namespace

TEST(ZooNoise, TheWhiteNoiseDensitiesOfEveryThirdMemberAreRecoveredWithinTenPercent) {
  const auto members = sim::zooMembers();
  int checked = 0;
  for (std::size_t i = 0; i < members.size(); i += 3) {
    const auto m = sim::atRest(members[i], 300);
    const auto rows = sim::simulateZooMember(m);
    std::vector<io::ImuSample> s(rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
      s[k].t = rows[k].t;
      s[k].gyr_b = rows[k].gyr;
      s[k].acc_b = rows[k].acc;
      s[k].mag_b = rows[k].mag;
    }
    const auto c = calib::calibrateNoise(s, true);
    const auto lsb = sim::zooLsb(m);
    const double gyr = withQuantisation(deg2rad(m.gyr_noise_dps), lsb.gyr, m.rate_hz);
    const double acc = withQuantisation(m.acc_noise, lsb.acc, m.rate_hz);
    const double mag = withQuantisation(m.mag_noise_uT, lsb.mag_uT, m.rate_hz);
    EXPECT_NEAR(rmsWhite(c, "gyr") / gyr, 1, 0.1) << m.name;
    EXPECT_NEAR(rmsWhite(c, "acc") / acc, 1, 0.1) << m.name;
    EXPECT_NEAR(rmsWhite(c, "mag") / m.mag_per_uT / mag, 1, 0.1) << m.name;
    std::printf("%-32s gyro %.3f acc %.3f mag %.3f of the density drawn (with quantisation)\n",
                m.name.c_str(), rmsWhite(c, "gyr") / gyr, rmsWhite(c, "acc") / acc,
                rmsWhite(c, "mag") / m.mag_per_uT / mag);
    ++checked;
  }
  EXPECT_EQ(checked, 14);
}
