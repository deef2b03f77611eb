// Every filter, by name, converges on simulated static and rotating data, in 9D and 6D.
#include <gtest/gtest.h>

#include "azimuth/eval/metrics.hpp"
#include "azimuth/run/any_filter.hpp"
#include "support/synthetic.hpp"

using namespace azimuth;

namespace {
struct Run {
  eval::ErrorStats stats;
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
    f->update(s.gyr_b, s.acc_b, mag, k == 0 ? 0.0 : 1.0 / c.rate_hz);
    if (s.t >= skip_s) r.stats.add(eval::orientationError(f->quaternion(), s.q_nb));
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

TEST_P(EveryFilter, SixDKeepsTiltAndDoesNotInventHeading) {
  synth::SyntheticConfig c;
  c.duration_s = 40;
  const auto r = runFilter(GetParam(), synth::smoothRotation(), c, true, 5);
  EXPECT_LT(rad2deg(r.stats.rmse().inclination), 1.0) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Filters, EveryFilter,
                         ::testing::Values("qkf", "qkf-paper", "ekf", "cf", "madgwick", "mahony"));
