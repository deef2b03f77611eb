// The q-KF on noisy simulated recordings with known truth: it converges and beats the
// accelerometer + magnetometer attitude alone (the paper's "Measured").
#include <gtest/gtest.h>

#include "azimuth/core/filters/paper_qkf.hpp"
#include "azimuth/eval/metrics.hpp"
#include "support/synthetic.hpp"

using namespace azimuth;
using azimuth::synth::SyntheticConfig;

namespace {
struct Scores {
  eval::ErrorStats filter, acc_mag;
};

Scores run(const synth::EulerTrajectory& traj, const SyntheticConfig& c, double skip_s,
           const PaperQkfParams<double>& p) {
  const auto samples = synth::simulate(traj, c);
  PaperQkf<double> f(p);
  Scores s;
  for (size_t k = 0; k < samples.size(); ++k) {
    const auto& x = samples[k];
    f.update(x.gyr_b, x.acc_b, x.mag_b, k == 0 ? 0.0 : 1.0 / c.rate_hz);
    Quaternion<double> z;
    attitudeFromAccMag(x.acc_b, x.mag_b, 0.0, z);
    if (x.t < skip_s) continue;
    s.filter.add(eval::orientationError(f.quaternion(), x.q_nb));
    s.acc_mag.add(eval::orientationError(z, x.q_nb));
  }
  return s;
}

PaperQkfParams<double> paramsFor(const SyntheticConfig& c) {
  PaperQkfParams<double> p;
  p.gyr_noise = c.gyr_noise;
  p.acc_noise = c.acc_noise;
  p.mag_noise = c.mag_noise;
  return p;
}
}  // namespace

TEST(PaperQkfScenario, StaticNoisyConverges) {
  SyntheticConfig c;
  c.duration_s = 60;
  for (auto att : {std::array<double, 3>{0, 0, 0}, {120, -30, -30}, {250, -60, 60}}) {
    const auto s = run(synth::staticAttitude(att[0], att[1], att[2]), c, 5.0, paramsFor(c));
    const auto f = s.filter.rmse(), m = s.acc_mag.rmse();
    // Measured: acc + mag alone scatter by a few tenths of a degree at these noise levels; the
    // filter averages that down by more than a factor of 3.
    EXPECT_LT(rad2deg(f.total), 0.3 * rad2deg(m.total)) << att[1] << " " << att[2];
    EXPECT_LT(rad2deg(s.filter.max().heading), 0.5);
    EXPECT_GT(rad2deg(m.total), 0.1);
  }
}

TEST(PaperQkfScenario, RotatingNoisyBeatsAccMagAlone) {
  SyntheticConfig c;
  c.duration_s = 90;
  c.seed = 4;
  const auto s = run(synth::smoothRotation(), c, 5.0, paramsFor(c));
  const auto f = s.filter.rmse(), m = s.acc_mag.rmse();
  EXPECT_LT(f.total, 0.6 * m.total);
  EXPECT_LT(rad2deg(f.total), 0.5);
}

TEST(PaperQkfScenario, ConvergesFromAWrongInitialAttitude) {
  SyntheticConfig c;
  c.duration_s = 30;
  const auto samples = synth::simulate(synth::smoothRotation(), c);
  PaperQkf<double> f(paramsFor(c));
  f.update(samples[0].gyr_b, samples[0].acc_b, samples[0].mag_b, 0.0);
  auto st = f.state();
  st.q_nb = Quaternion<double>::exp(Vec3<double>(0.5, -0.4, 1.5)) * st.q_nb;  // ~95 deg off
  st.P = 0.1 * (Mat4<double>::Identity() - st.q_nb.wxyz() * st.q_nb.wxyz().transpose());
  f.setState(st);
  for (size_t k = 1; k < samples.size(); ++k)
    f.update(samples[k].gyr_b, samples[k].acc_b, samples[k].mag_b, 1.0 / c.rate_hz);
  EXPECT_LT(rad2deg(eval::orientationError(f.quaternion(), samples.back().q_nb).total), 1.0);
}
