// Every filter, by name, converges on simulated static and rotating data, in 9D and 6D.
#include <gtest/gtest.h>

#include "azimuth/core/status.hpp"
#include "azimuth/eval/metrics.hpp"
#include "azimuth/run/any_filter.hpp"
#include "support/synthetic.hpp"

using namespace azimuth;

namespace {
struct Run {
  eval::ErrorStats stats;
  std::vector<double> heading_error;  ///< signed heading error of each scored row [rad]
  bool heading_fused = false;         ///< some row had the heading-update bit
  bool heading_unknown_always = true;  ///< every scored row had the heading-unknown bit
};

Run runFilter(const std::string& name, const synth::EulerTrajectory& traj,
              const synth::SyntheticConfig& c, bool six_d, double skip_s) {
  auto f = run::makeFilter(name);
  const auto samples = synth::simulate(traj, c);
  const double nan = std::nan("");
  Run r;
  for (size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    const Vec3<double> mag = six_d ? Vec3<double>(nan, nan, nan) : s.mag_b;
    const std::uint32_t st = f->update(s.gyr_b, s.acc_b, mag, k == 0 ? 0.0 : 1.0 / c.rate_hz);
    if (s.t < skip_s) continue;
    r.stats.add(eval::orientationError(f->quaternion(), s.q_nb));
    r.heading_error.push_back(
        wrapPi(eulerFromQuat(f->quaternion()).yaw - eulerFromQuat(s.q_nb).yaw));
    r.heading_fused = r.heading_fused || (st & kStatusHeadingUpdate);
    r.heading_unknown_always = r.heading_unknown_always && (st & kStatusHeadingUnknown);
  }
  return r;
}

class EveryFilter : public ::testing::TestWithParam<std::string> {};
}  // namespace

TEST_P(EveryFilter, StaticConvergesIn9D) {
  synth::SyntheticConfig c;
  c.duration_s = 40;
  const auto r = runFilter(GetParam(), synth::staticAttitude(200, -30, 40), c, false, 20);
  EXPECT_LT(rad2deg(r.stats.rmse().total), 0.5) << GetParam();
}

TEST_P(EveryFilter, RotatingStaysAccurateIn9D) {
  synth::SyntheticConfig c;
  c.duration_s = 60;
  const auto r = runFilter(GetParam(), synth::smoothRotation(), c, false, 5);
  EXPECT_LT(rad2deg(r.stats.rmse().total), 2.0) << GetParam();
}

// Without a magnetometer the tilt is kept, and the heading is the gyro's alone: the filter
// starts it somewhere (the truth starts at yaw 200 deg), says it is unknown on every row, fuses
// no heading, and the heading error does not move while the body turns (no heading is invented
// from the accelerometer). The gyro is bias-free here; the pitch and roll keep the yaw of the ZYX
// angles well defined (|pitch| < 45 deg).
TEST_P(EveryFilter, SixDKeepsTiltAndDoesNotInventHeading) {
  synth::SyntheticConfig c;
  c.duration_s = 40;
  const auto turn = synth::smoothRotation(30, 30, 20);
  const auto traj = [turn](double t) {
    auto e = turn(t);
    e.yaw = wrapPi(e.yaw + deg2rad(200.0));
    return e;
  };
  const auto r = runFilter(GetParam(), traj, c, true, 5);
  EXPECT_LT(rad2deg(r.stats.rmse().inclination), 1.0) << GetParam();
  EXPECT_FALSE(r.heading_fused) << GetParam();
  EXPECT_TRUE(r.heading_unknown_always) << GetParam();
  ASSERT_FALSE(r.heading_error.empty());
  double drift = 0;
  for (double e : r.heading_error)
    drift = std::max(drift, std::fabs(wrapPi(e - r.heading_error.front())));
  EXPECT_LT(rad2deg(drift), 1.0) << GetParam() << ": the 6D heading moved by itself";
}

INSTANTIATE_TEST_SUITE_P(Filters, EveryFilter,
                         ::testing::Values("qkf", "qkf-paper", "ekf", "cf", "madgwick", "mahony"));
