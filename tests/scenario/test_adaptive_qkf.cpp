// The adaptive q-KF's claims on simulated data (issue 7): the magnetometer cannot tilt the
// estimate, a constant gyro bias is estimated away, sustained acceleration leaves the heading.
#include <gtest/gtest.h>

#include "azimuth/core/adaptive_qkf.hpp"
#include "azimuth/eval/metrics.hpp"
#include "support/synthetic.hpp"

using namespace azimuth;

namespace {
// Rest for `rest_s`, then smooth rotation.
synth::EulerTrajectory restThenRotate(double rest_s) {
  const auto rot = synth::smoothRotation(30, 30, 15);
  const auto e0 = rot(0.0);
  return [=](double t) { return t < rest_s ? e0 : rot(t - rest_s); };
}

struct Trace {
  std::vector<EulerZYX<double>> euler;
  eval::ErrorStats after;  // errors after `settle_s`
  std::vector<eval::OrientationError> errors;
};

Trace run(const synth::SyntheticConfig& c, const synth::EulerTrajectory& traj, double settle_s,
          AdaptiveQkfParams<double> p = {}) {
  AdaptiveQkf<double> f(p);
  Trace tr;
  const auto samples = synth::simulate(traj, c);
  for (size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    f.update(s.gyr_b, s.acc_b, s.mag_b, k == 0 ? 0.0 : 1.0 / c.rate_hz);
    tr.euler.push_back(f.euler());
    const auto e = eval::orientationError(f.quaternion(), s.q_nb);
    tr.errors.push_back(e);
    if (s.t >= settle_s) tr.after.add(e);
  }
  return tr;
}
}  // namespace

TEST(AdaptiveQkf, MagneticDisturbanceLeavesPitchAndRollAlone) {
  synth::SyntheticConfig c;
  c.duration_s = 60;
  const auto traj = restThenRotate(5);
  const Trace clean = run(c, traj, 0);
  c.mag_disturbance_n = Vec3<double>(15, -10, 5);  // a magnet nearby: 19 uT
  c.disturbance_start_s = 20;
  c.disturbance_end_s = 35;
  const Trace disturbed = run(c, traj, 0);
  double max_tilt_diff = 0;
  for (size_t k = 0; k < clean.euler.size(); ++k) {
    max_tilt_diff =
        std::max(max_tilt_diff, std::fabs(wrapPi(clean.euler[k].pitch - disturbed.euler[k].pitch)));
    if (std::cos(clean.euler[k].pitch) > 0.1)
      max_tilt_diff =
          std::max(max_tilt_diff, std::fabs(wrapPi(clean.euler[k].roll - disturbed.euler[k].roll)));
  }
  EXPECT_LT(rad2deg(max_tilt_diff), 0.1);
  // And the heading survives the disturbance (rejected, then the clean field is used again).
  EXPECT_LT(rad2deg(disturbed.after.max().heading), 3.0);
}

// A magnet fixed to the sensor (hard iron, 25 uT in the body frame) for 40 s while it turns:
// the online sphere fit finds the offset, the corrected field passes the disturbance test, and
// the heading keeps following the magnetometer instead of drifting on the gyro.
TEST(AdaptiveQkf, AttachedMagnetIsEstimatedAndSubtracted) {
  synth::SyntheticConfig c;
  c.duration_s = 80;
  c.mag_offset_b = Vec3<double>(12, -18, 12);
  c.disturbance_start_s = 20;
  c.disturbance_end_s = 60;
  // Hand-held turning (the offset is observable only while the sensor turns).
  const auto rot = synth::smoothRotation(40, 50, 30);
  const auto traj = [rot](double t) { return t < 5 ? rot(0.0) : rot(t - 5); };
  // A bias change after the rest phase (3 deg per minute about z): only the magnetometer can
  // catch the heading drift it causes.
  const Vec3<double> bias_change(0, 0, deg2rad(0.05));
  AdaptiveQkfParams<double> p;
  AdaptiveQkf<double> f(p);
  AdaptiveQkfParams<double> p_off;
  p_off.hard_iron = false;
  AdaptiveQkf<double> off(p_off);
  const auto samples = synth::simulate(traj, c);
  eval::ErrorStats with, without;
  int used = 0, n = 0;
  for (size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    const double dt = k == 0 ? 0.0 : 1.0 / c.rate_hz;
    const Vec3<double> g = s.gyr_b + (s.t > 6 ? bias_change : Vec3<double>::Zero());
    const std::uint32_t flags = f.update(g, s.acc_b, s.mag_b, dt);
    off.update(g, s.acc_b, s.mag_b, dt);
    if (s.t > 30 && s.t < 60) {
      with.add(eval::orientationError(f.quaternion(), s.q_nb));
      without.add(eval::orientationError(off.quaternion(), s.q_nb));
      used += (flags & kStatusHardIron) && !(flags & kStatusMagRejected);
      ++n;
    }
    if (s.t > 50 && s.t < 60) {
      EXPECT_LT((f.diagnostics().mag_offset_b - c.mag_offset_b).norm(), 1.0) << s.t;
    }
    if (s.t > 70) {
      EXPECT_LT(f.diagnostics().mag_offset_b.norm(), 1e-9) << s.t;  // the magnet is gone
    }
  }
  std::printf(
      "attached magnet: heading rmse %.3f deg with the estimate, %.3f without; corrected "
      "field used %.0f%% of 30-60 s\n",
      rad2deg(with.rmse().heading), rad2deg(without.rmse().heading), 100.0 * used / n);
  EXPECT_GT(used, n / 2);
  EXPECT_LT(rad2deg(with.rmse().heading), 1.0);
  EXPECT_LT(2 * with.rmse().heading, without.rmse().heading);
}

TEST(AdaptiveQkf, ConstantGyroBiasIsEstimated) {
  synth::SyntheticConfig c;
  c.duration_s = 100;
  const auto traj = restThenRotate(5);
  // Converged: 5 s at rest (the bias is measured), then 3 heading time constants of motion
  // (the heading error gathered before the bias was known decays with tau_mag).
  const double settle = 5 + 3 * AdaptiveQkfParams<double>().tau_mag;
  const Trace no_bias = run(c, traj, settle);
  c.gyr_bias = Vec3<double>(deg2rad(1.0), deg2rad(-0.6), deg2rad(0.8)).normalized() * deg2rad(1.0);
  const Trace bias = run(c, traj, settle);
  // No worse than without a bias (2% for the different path the noise takes).
  EXPECT_LE(bias.after.rmse().total, 1.02 * no_bias.after.rmse().total)
      << rad2deg(bias.after.rmse().total) << " vs " << rad2deg(no_bias.after.rmse().total);
  AdaptiveQkfParams<double> off;
  off.estimate_bias = false;
  const Trace ignored = run(c, traj, settle, off);
  EXPECT_GT(ignored.after.rmse().total, 2 * bias.after.rmse().total);  // the state matters
}

// A sustained acceleration (a vehicle speeding up, a centripetal turn) passes the 3 s low-pass;
// the hold detects the tilt corrections it causes, undoes them and keeps the tilt, and with it the
// heading, on the gyro. Issue 7's goal, heading within 0.5 deg, for 1.1 m/s^2 over 10 s and
// 2 m/s^2 over 15 s and 25 s (measured 0.25, 0.29 and 0.32 deg; 5.6, 20.3 and 32.3 without the
// hold). The hold must also end (inclination recovers) once the acceleration stops. Longer than
// the longest hold (acc_hold_max_time, 30 s), the acceleration is taken for gravity.
TEST(AdaptiveQkf, SustainedAccelerationLeavesTheHeading) {
  struct Case {
    Vec3<double> accel_n;
    double start, end, max_heading_deg;
  };
  for (const Case& k : {Case{Vec3<double>(1.0, 0.5, 0.0), 25, 35, 0.5},
                        Case{Vec3<double>(-0.6, -1.9, 0.0), 25, 40, 0.5},
                        Case{Vec3<double>(-0.6, -1.9, 0.0), 25, 50, 0.5}}) {
    synth::SyntheticConfig c;
    c.duration_s = 80;
    c.accel_n = k.accel_n;
    c.accel_start_s = k.start;
    c.accel_end_s = k.end;
    const Trace tr = run(c, restThenRotate(5), 10);
    AdaptiveQkfParams<double> off;
    off.acc_hold = false;
    const Trace unheld = run(c, restThenRotate(5), 10, off);
    double max_heading = 0, max_heading_unheld = 0, late_inclination = 0;
    for (size_t i = static_cast<size_t>(k.start * c.rate_hz); i < tr.errors.size(); ++i) {
      max_heading = std::max(max_heading, tr.errors[i].heading);
      max_heading_unheld = std::max(max_heading_unheld, unheld.errors[i].heading);
      if (static_cast<double>(i) / c.rate_hz > k.end + 15)
        late_inclination = std::max(late_inclination, tr.errors[i].inclination);
    }
    std::printf("%.1f m/s^2 for %.0f s: max heading error %.3f deg (%.3f without the hold)\n",
                k.accel_n.norm(), k.end - k.start, rad2deg(max_heading),
                rad2deg(max_heading_unheld));
    EXPECT_LT(rad2deg(max_heading), k.max_heading_deg);
    EXPECT_GT(max_heading_unheld, 3 * max_heading);  // the hold is what does it
    EXPECT_LT(rad2deg(late_inclination), 0.5);       // and it ends
  }
}

// An acceleration longer than the longest hold: at the end of the hold the estimate moves to
// the low-passed vertical gradually (the low-pass restarts from the held vertical) instead of in
// one step (P_tilt has grown during the hold, so the gain is near one), and the catch-up is not
// learnt as gyro bias. Before this was handled the release stepped the inclination by 10 deg and
// the bias by 0.4 deg/s.
TEST(AdaptiveQkf, TheLongestHoldEndsWithoutAJump) {
  synth::SyntheticConfig c;
  c.duration_s = 80;
  c.accel_n = Vec3<double>(-0.6, -1.9, 0.0);
  c.accel_start_s = 25;
  c.accel_end_s = 65;
  const AdaptiveQkfParams<double> p;
  AdaptiveQkf<double> f(p);
  const auto samples = synth::simulate(restThenRotate(5), c);
  double hold_start = -1, release = -1, prev_inclination = 0, max_step = 0;
  Vec3<double> bias_at_release = Vec3<double>::Zero();
  double max_bias_change = 0;
  for (size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    const bool was_holding = f.state().acc_holding;
    f.update(s.gyr_b, s.acc_b, s.mag_b, k == 0 ? 0.0 : 1.0 / c.rate_hz);
    const double inclination = eval::orientationError(f.quaternion(), s.q_nb).inclination;
    if (!was_holding && f.state().acc_holding && hold_start < 0) hold_start = s.t;
    if (was_holding && !f.state().acc_holding && release < 0) {
      release = s.t;
      bias_at_release = f.bias();
    }
    if (release >= 0 && s.t < release + 1)
      max_step = std::max(max_step, std::fabs(inclination - prev_inclination));
    if (release >= 0 && s.t < release + 3 * p.acc_lowpass_tau)
      max_bias_change = std::max(max_bias_change, (f.bias() - bias_at_release).norm());
    prev_inclination = inclination;
  }
  ASSERT_GT(hold_start, 25);
  EXPECT_NEAR(release - hold_start, p.acc_hold_max_time, 0.02);
  EXPECT_LT(release, c.accel_end_s);  // released by the longest hold, acceleration still on
  std::printf(
      "longest hold released at %.1f s: max inclination step %.3f deg, bias change %.4f deg/s\n",
      release, rad2deg(max_step), rad2deg(max_bias_change));
  EXPECT_LT(rad2deg(max_step), 0.1);
  EXPECT_LT(rad2deg(max_bias_change), 0.01);
}
