// The default filter's parts on their own, with synthetic inputs whose answer is known: the sample
// clock, gyro saturation, rest detection, the tilt measurement (its lag Jacobian against the
// response of the low-pass to a bias error, its start-up, its bounded rejection), the magnetic
// reference (in any unit) and the heading measurement (its tilt coupling against a numerical
// derivative, its re-acquisition).
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <tuple>

#include "azimuth/core/math/so3.hpp"
#include "azimuth/core/parts/gyro_saturation.hpp"
#include "azimuth/core/parts/heading_measurement.hpp"
#include "azimuth/core/parts/mag_reference.hpp"
#include "azimuth/core/parts/noise_levels.hpp"
#include "azimuth/core/parts/rest_detector.hpp"
#include "azimuth/core/parts/sample_clock.hpp"
#include "azimuth/core/parts/tilt_measurement.hpp"

using namespace azimuth;
using namespace azimuth::parts;
using V3 = Vec3<double>;

// ---- SampleClock ----------------------------------------------------------------------------

TEST(SampleClock, RefusesUnusablePeriods) {
  SampleClock<double>::State s;
  for (double dt : {0.0, -0.01, 1e-310, 1e-7, 6.0, std::numeric_limits<double>::quiet_NaN(),
                    std::numeric_limits<double>::infinity()}) {
    EXPECT_FALSE(SampleClock<double>::update(s, dt).valid) << dt;
  }
  EXPECT_EQ(s.nominal, 0.0);  // nothing refused was learnt
  EXPECT_TRUE(SampleClock<double>::update(s, 0.01).valid);
}

TEST(SampleClock, FollowsAJitteredRateFlagsGapsAndRetunesOnARateChange) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  SampleClock<double>::State s;
  int retunes = 0;
  for (int k = 0; k < 2000; ++k) {
    const auto d = SampleClock<double>::update(s, 0.004 * (1 + jitter(rng)));
    EXPECT_FALSE(d.gap);
    retunes += d.retune;
  }
  EXPECT_NEAR(s.nominal, 0.004, 0.004 * 0.02);
  EXPECT_GE(retunes, 1);  // the first sample, and while the running period settles ...
  retunes = 0;
  for (int k = 0; k < 2000; ++k)
    retunes += SampleClock<double>::update(s, 0.004 * (1 + jitter(rng))).retune;
  EXPECT_EQ(retunes, 0);  // ... then 10 % jitter stays within the tolerance
  // A lost stretch of samples: a gap, and the period stays.
  EXPECT_TRUE(SampleClock<double>::update(s, 0.02).gap);
  EXPECT_NEAR(s.nominal, 0.004, 0.004 * 0.02);
  // The rate changes for good (250 -> 50 Hz): retuned after kRetuneSamples, gaps until then.
  // (The lost stretch above counts as the first sample at the new rate.)
  bool retuned = false;
  int gaps = 0, k = 0;
  for (; k < SampleClock<double>::kRetuneSamples && !retuned; ++k) {
    const auto d = SampleClock<double>::update(s, 0.02);
    retuned = d.retune;
    gaps += d.gap;
  }
  EXPECT_TRUE(retuned);
  EXPECT_EQ(k, SampleClock<double>::kRetuneSamples - 1);
  EXPECT_EQ(gaps, k - 1);
  EXPECT_DOUBLE_EQ(s.nominal, 0.02);
  EXPECT_FALSE(SampleClock<double>::update(s, 0.02).gap);
}

// A logger that delivers in bursts: a 125 Hz sensor's samples are stamped when they arrive; the
// link stalls for 0.1-0.6 s now and then, and the samples queued meanwhile arrive 2 ms apart
// until the queue is empty. No gap; every sample is integrated over about one period, and the
// integrated time keeps up with the stamps. A stall that is not made up is a gap of its length,
// reported (unseen, the motion over it unknown) on the first sample that comes at the rate.
TEST(SampleClock, BurstsAfterAStallAreDeliveryNotGaps) {
  const double T = 0.008;
  SampleClock<double>::State s;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> stall(0.1, 0.6);
  double delivered = 0, blocked_until = 0, t_step = 0;
  double next_stall = 2.0;
  for (int k = 1; k < 125 * 60; ++k) {
    const double taken = k * T;
    if (taken >= next_stall) {
      blocked_until = taken + stall(rng);
      next_stall = blocked_until + 3.0;
    }
    const double arrives = std::max({taken, blocked_until, delivered + 0.002});
    const auto d = SampleClock<double>::update(s, k == 1 ? T : arrives - delivered);
    EXPECT_TRUE(d.valid);
    EXPECT_FALSE(d.gap) << "t " << taken;
    if (k > 1) t_step += d.step;
    delivered = arrives;
  }
  EXPECT_NEAR(t_step, delivered - T, 2 * T);  // the integrated time keeps up with the stamps
  EXPECT_NEAR(s.nominal, T, 0.01 * T);
  // A stall of 1 s followed by samples at the rate: a gap of 1 s - T, reported one sample late.
  EXPECT_FALSE(SampleClock<double>::update(s, 1.0).gap);
  const auto d = SampleClock<double>::update(s, T);
  EXPECT_TRUE(d.gap);
  EXPECT_NEAR(d.unseen, 1.0 - T, 1e-9);
  EXPECT_DOUBLE_EQ(d.step, T);
}

// ---- NoiseLevels ----------------------------------------------------------------------------

// The gyro's level grows only when both channels' innovations exceed their spread (a gyro error
// turns the estimate about every axis); an excess in the heading alone is a magnetometer error
// (learnt as sigma_e, its variance), in the tilt alone an acceleration: beta stays 1.
TEST(NoiseLevels, TheGyroIsBlamedOnlyWhenBothChannelsExceed) {
  using NL = NoiseLevels<double>;
  const NL::Params p;
  const auto c = NL::setup(0.025);
  std::mt19937 rng(4);
  std::normal_distribution<double> n01(0, 1);
  const auto run = [&](double tilt_scale, double heading_scale) {
    NL::State s;
    for (int k = 0; k < 40 * 120; ++k) {  // 120 s of 40 Hz updates
      const double a = tilt_scale * n01(rng), b = tilt_scale * n01(rng);
      NL::tilt(p, c, s, 0.5 * (a * a + b * b), 1e-6 * (a * a + b * b), 1e-6);
      NL::heading(p, c, s, 1e-3 * heading_scale * n01(rng), 1e-6);
    }
    return s;
  };
  const auto consistent = run(1, 1), mag = run(1, 3), acc = run(3, 1), gyro = run(3, 3);
  EXPECT_NEAR(consistent.beta(), 1.0, 1e-9);
  EXPECT_NEAR(mag.beta(), 1.0, 1e-9);
  EXPECT_NEAR(acc.beta(), 1.0, 1e-9);
  // Both channels exceed: the gyro is blamed (sigma_e^2 absorbs the heading's share as it learns,
  // so beta settles at a few, not at the full excess).
  EXPECT_GT(gyro.beta(), 3.0);
  // sigma_e^2 learns the heading's excess: 3^2 - 1 of the spread.
  EXPECT_NEAR(mag.sigma_e2, 8e-6, 2e-6);
  EXPECT_LT(consistent.sigma_e2, 1e-6);
  // Off: nothing is learnt.
  NL::Params off;
  off.learn = false;
  NL::State s;
  NL::heading(off, c, s, 1.0, 1e-6);
  EXPECT_EQ(s.beta(), 1.0);
  EXPECT_EQ(s.sigma_e2, 0.0);
}

// ---- GyroSaturation -------------------------------------------------------------------------

TEST(GyroSaturation, StatedRange) {
  GyroSaturation<double>::Params p;
  p.range = deg2rad(250.0);
  GyroSaturation<double>::State s;
  EXPECT_FALSE(GyroSaturation<double>::update(p, s, V3(deg2rad(240.0), 0, 0)));
  EXPECT_TRUE(GyroSaturation<double>::update(p, s, V3(0, -deg2rad(250.0), 0)));
  EXPECT_FALSE(GyroSaturation<double>::update(p, s, V3(0, 0, deg2rad(100.0))));
}

// A swinging motion sampled at 1 kHz: clipped at 4 rad/s the range is learnt from its plateaus
// and every clipped sample is flagged after that; quantised but unclipped (amplitudes growing,
// so every peak is a new maximum at a new level) nothing is learnt.
TEST(GyroSaturation, PlateausAtOneLevelAreTheRangeAndQuantisationIsNot) {
  const double dt = 0.001, q = 0.01;
  for (bool clipped : {true, false}) {
    GyroSaturation<double>::Params p;
    GyroSaturation<double>::State s;
    int flagged = 0, clipped_after_learning = 0;
    for (double t = 0; t < 10; t += dt) {
      const double amp = clipped ? 6.0 : 2.5 + 0.1 * t;
      double w = amp * std::sin(2 * kPi<double> * 1.0 * t);
      if (clipped) w = std::max(-4.0, std::min(4.0, w));
      w = q * std::round(w / q);
      const bool learnt = s.learnt_range > 0;
      const bool sat = GyroSaturation<double>::update(p, s, V3(0.1, w, -0.2));
      flagged += sat;
      if (learnt && std::fabs(w) >= 4.0) clipped_after_learning += !sat;
    }
    if (clipped) {
      EXPECT_DOUBLE_EQ(s.learnt_range, 4.0);
      EXPECT_GT(flagged, 1000);
      EXPECT_EQ(clipped_after_learning, 0);
    } else {
      EXPECT_EQ(s.learnt_range, 0.0);
      EXPECT_EQ(flagged, 0);
    }
  }
}

// ---- RestDetector ---------------------------------------------------------------------------

namespace {
struct RestRun {
  int measurements = 0, rest_intervals = 0;
  V3 last_mean = V3::Zero();
};
// 40 Hz intervals of n = 10 samples: gyro = bias + rotation about the vertical at rate_z (the
// acc and mag directions turning with it), white noise on each interval mean.
RestRun runRest(double rate_z_dps, double shake, double seconds, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  const double di = 0.025, samples = 10;
  const V3 bias(0.01, -0.02, 0.005);
  const V3 g_b(0.3, -0.2, -9.8), h_n(20, 0, 40);
  RestDetector<double>::Params p;
  const auto c = RestDetector<double>::setup(di);
  RestDetector<double>::State s;
  RestRun out;
  for (double t = 0; t < seconds; t += di) {
    const auto q = Quaternion<double>::exp(V3(0, 0, deg2rad(rate_z_dps) * t));
    const V3 gyr = bias + V3(0, 0, deg2rad(rate_z_dps)) + 2e-4 * V3(n(rng), n(rng), n(rng));
    const V3 acc = q.conjugate().rotate(g_b) + 2e-3 * V3(n(rng), n(rng), n(rng));
    const V3 mag = q.conjugate().rotate(h_n) + 0.02 * V3(n(rng), n(rng), n(rng));
    const auto d =
        RestDetector<double>::update(p, c, s, gyr, acc, shake * shake, mag, true, samples, di);
    out.rest_intervals += d.rest;
    if (d.measurement) {
      ++out.measurements;
      out.last_mean = d.mean_gyr;
      // Each axis's error is covered by the noise of the mean and the rotation the direction
      // tests cannot exclude (vertical: about gravity's direction; horizontal: across it).
      const V3 err = d.mean_gyr - bias;
      const V3 up = d.vertical_b;
      const double noise2 = 2e-4 * 2e-4 / (d.samples / samples);
      EXPECT_LT(std::fabs(err.dot(up)),
                3 * std::sqrt(noise2 + d.vertical_sigma * d.vertical_sigma));
      EXPECT_LT((err - err.dot(up) * up).norm(),
                3 * std::sqrt(2 * (noise2 + d.horizontal_sigma * d.horizontal_sigma)));
    }
  }
  return out;
}
}  // namespace

TEST(RestDetector, MeasuresTheBiasAtRest) {
  const auto r = runRest(0.0, 0.01, 10.0, 1);
  // Rest from min_time (1.5 s) on, one measurement per 0.25 s segment.
  EXPECT_GE(r.measurements, 30);
  EXPECT_LT((r.last_mean - V3(0.01, -0.02, 0.005)).norm(), 1e-4);
}

TEST(RestDetector, ASlowSteadyTurnIsNotRestOrNotMistakenForABias) {
  // 0.5-2 deg/s about the vertical: the gyro alone would take it for a bias (below 2 deg/s); the
  // field's direction in the body frame turns with it (at cos(dip) of the rate). From 1 deg/s on
  // that is seen within min_time; at 0.5 deg/s a rest may pass, but its measurements state the
  // rotation they cannot exclude (checked in runRest).
  for (double rate : {0.5, 1.0, 2.0}) {
    const auto r = runRest(rate, 0.01, 60.0, 2);
    if (rate >= 1.0) {
      EXPECT_EQ(r.measurements, 0) << rate;
    }
    EXPECT_LT(r.rest_intervals, 60 / 0.025 / 20) << rate;  // at rest less than 5 % of the time
  }
}

TEST(RestDetector, ShakingIsNotRest) {
  EXPECT_EQ(runRest(0.0, 1.0, 10.0, 3).rest_intervals, 0);
}

// ---- TiltMeasurement ------------------------------------------------------------------------

namespace {
const V3 kUp(0, 0, -9.81);  // specific force at rest in NED [m/s^2]
}

using TiltM = TiltMeasurement<double>;

// One tilt measurement at 40 Hz measurement intervals, for the tests below.
struct TiltRig {
  static constexpr double kDi = 0.025;  // [s]
  TiltM::Params p;
  TiltM::Coefficients c;
  TiltM::State s;
  explicit TiltRig(bool robust = true) {
    p.robust = robust;
    c = TiltM::setup(p, kDi);
  }
  std::tuple<TiltM::Params&, TiltM::Coefficients&, TiltM::State&> parts() { return {p, c, s}; }
};

// The lag Jacobian J says how a gyro bias error e shows in the low-passed tilt: an estimate that
// integrates a wrong bias drifts by d_k = d_0 - (sum of G) e; the low-pass of the specific force
// rotated with that estimate then shows y = (d_now + J e)_xy. Simulated here to first order with
// random interval rotations G and a tiny e, through the warm-up and the hand-over to the
// Butterworth, against J as the part computes it by recursion.
TEST(TiltMeasurement, LagJacobianIsTheLowPassResponseToABiasError) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  TiltRig rig(false);
  auto [p, c, s] = rig.parts();
  const double di = TiltRig::kDi;
  const V3 e(2e-6, -3e-6, 1e-6);  // [rad/s]
  V3 d(1e-6, -1e-6, 0);           // attitude error, q_true = Exp(d) q_est
  double worst = 0, scale = 0;
  for (int k = 0; k < 2400; ++k) {  // 60 s; at k = 0 the low-pass starts: J = 0
    // The body turns: G = sum R dt over the interval with R wandering.
    const auto R = Quaternion<double>::exp(V3(0.5 * std::sin(0.1 * k), 0.4 * std::cos(0.07 * k),
                                              0.02 * k + 0.1 * n(rng)))
                       .toRotationMatrix();
    const Mat3<double> G = di * R;
    d -= G * e;
    const V3 acc_n = so3::exp<double>(-d).rotate(kUp);  // R_est f_b = Exp(-d) f_n
    const auto out = TiltM::update(p, c, s, acc_n, G, 0.0, di);
    ASSERT_TRUE(out.usable);
    const Eigen::Vector2d expected = d.head<2>() + out.J * e;
    worst = std::max(worst, (out.y - expected).norm());
    scale = std::max(scale, (out.J * e).norm());
  }
  EXPECT_GT(scale, 1e-6);          // the lag matters: J e is not negligible ...
  EXPECT_LT(worst, 1e-3 * scale);  // ... and J predicts it
}

// A start-up that a few corrupt samples cannot poison: the first two intervals read
// (30, -20, 5) m/s^2, then the sensor rests; the tilt seen is within 1 deg after at most 3 s.
TEST(TiltMeasurement, CorruptFirstSamplesFadeWithinThreeSeconds) {
  TiltRig rig;
  auto [p, c, s] = rig.parts();
  const double di = TiltRig::kDi;
  double t = 0, last_bad = 0;
  for (int k = 0; k < 400; ++k, t += di) {
    const V3 acc_n = k < 2 ? V3(30, -20, 5) : kUp;
    const auto out = TiltM::update(p, c, s, acc_n, di * Mat3<double>::Identity(), 1e-4, di);
    if (!out.usable || out.y.norm() > deg2rad(1.0)) last_bad = t;
  }
  EXPECT_LT(last_bad, 3.0);
}

// A sustained horizontal acceleration that the low-pass cannot average out: the low-passed
// vector's norm exceeds gravity's, the innovation is large, the sample is rejected; the rejection
// ends (lost: the filter re-acquires its tilt) after at most kMaxRejectTime.
TEST(TiltMeasurement, SustainedAccelerationIsRejectedForABoundedTime) {
  TiltRig rig;
  auto [p, c, s] = rig.parts();
  const double di = TiltRig::kDi;
  double t = 0, first_reject = -1, lost_at = -1;
  for (; t < 60 && lost_at < 0; t += di) {
    const V3 acc_n = t < 10 ? kUp : V3(3.0, 0, -9.81);  // 3 m/s^2 from 10 s on
    const auto out = TiltM::update(p, c, s, acc_n, di * Mat3<double>::Identity(), 1e-6, di);
    if (out.rejected && first_reject < 0) first_reject = t;
    if (out.lost) lost_at = t;
  }
  ASSERT_GT(first_reject, 10.0);
  EXPECT_LT(first_reject, 13.0);
  ASSERT_GT(lost_at, 0);
  EXPECT_LE(lost_at - first_reject, TiltM::Params().max_reject_time + 1.0);
}

// A large innovation with the norm of gravity is the filter's own tilt being wrong (a gyro
// glitch): lost after kConfirmTime, never rejected.
TEST(TiltMeasurement, AWrongTiltWithANormalNormIsLostQuickly) {
  TiltRig rig;
  auto [p, c, s] = rig.parts();
  const double di = TiltRig::kDi;
  double t = 0, lost_at = -1;
  for (; t < 20 && lost_at < 0; t += di) {
    // From 10 s on the estimate is 20 deg off about x: the specific force arrives turned.
    const V3 acc_n = t < 10 ? kUp : so3::exp<double>(V3(deg2rad(20.0), 0, 0)).rotate(kUp);
    const auto out = TiltM::update(p, c, s, acc_n, di * Mat3<double>::Identity(), 1e-6, di);
    if (out.lost) lost_at = t;
  }
  // (While the low-pass moves between the two directions its output is shorter than g, which
  // reads as an acceleration for a moment: rejected meanwhile, at most.)
  ASSERT_GT(lost_at, 10.0);
  EXPECT_LT(lost_at, 10.0 + 3 * p.lowpass_tau);
}

// ---- MagReference ---------------------------------------------------------------------------

namespace {
// A scripted field: clean 40 s, +30 % in norm for 5 s (a passing magnet), clean again, then from
// 70 s a new field (dip 30 deg instead of 60) for good, with the body turning at 30 deg/s.
struct MagTrace {
  std::vector<int> disturbed, new_field;
};
MagTrace runMag(double unit) {
  MagReference<double>::Params p;
  const double di = 0.025;
  const auto c = MagReference<double>::setup(di);
  MagReference<double>::State s;
  MagTrace out;
  for (double t = 0; t < 120; t += di) {
    const double dip = t < 70 ? deg2rad(60.0) : deg2rad(30.0);
    V3 h(std::cos(dip), 0, std::sin(dip));
    h *= 48.0 * unit * (t >= 40 && t < 45 ? 1.3 : 1.0);
    const auto d = MagReference<double>::update(p, c, s, h, deg2rad(30.0), deg2rad(0.5), di);
    out.disturbed.push_back(d.disturbed);
    out.new_field.push_back(d.new_field);
  }
  return out;
}
}  // namespace

TEST(MagReference, RejectsAPassingMagnetAcceptsANewFieldAndIsUnitFree) {
  const MagTrace uT = runMag(1.0);
  const double di = 0.025;
  auto at = [&](const std::vector<int>& v, double t) { return v[static_cast<size_t>(t / di)]; };
  EXPECT_FALSE(at(uT.disturbed, 35.0));
  EXPECT_TRUE(at(uT.disturbed, 41.0));
  EXPECT_TRUE(at(uT.disturbed, 45.5));  // clean for less than kCleanTime
  EXPECT_FALSE(at(uT.disturbed, 50.0));
  EXPECT_TRUE(at(uT.disturbed, 75.0));
  // The new field, seen while turning, becomes the reference after new_field_time.
  int first_new = -1;
  for (size_t k = 0; k < uT.new_field.size(); ++k)
    if (uT.new_field[k] && first_new < 0) first_new = static_cast<int>(k);
  ASSERT_GE(first_new, 0);
  EXPECT_NEAR(first_new * di, 70.0 + MagReference<double>::Params().new_field_time, 2.0);
  EXPECT_FALSE(at(uT.disturbed, 110.0));
  // nT, normalised-like and gauss-like units decide the same on every sample.
  for (double unit : {1000.0, 1.0 / 50.0, 0.01}) {
    const MagTrace other = runMag(unit);
    EXPECT_EQ(other.disturbed, uT.disturbed) << unit;
    EXPECT_EQ(other.new_field, uT.new_field) << unit;
  }
}

// A field that stays different while the body is still is taken as the reference after
// kMaxRejectTime at the latest: no rejection latches.
TEST(MagReference, RejectionHasABoundedLife) {
  MagReference<double>::Params p;
  const double di = 0.025;
  const auto c = MagReference<double>::setup(di);
  MagReference<double>::State s;
  double accepted_at = -1;
  for (double t = 0; t < 200 && accepted_at < 0; t += di) {
    const V3 h = t < 20 ? V3(20, 0, 40) : V3(35, 0, 40);
    if (MagReference<double>::update(p, c, s, h, 0.0, 0.0, di).new_field) accepted_at = t;
  }
  ASSERT_GT(accepted_at, 20.0);
  EXPECT_LE(accepted_at,
            20.0 + MagReference<double>::Params().max_reject_time + 1.0);  // + the low-pass
}

// ---- HeadingMeasurement ---------------------------------------------------------------------

// y = D - azimuth(h_est) with h_est = Exp(-d) h_true: to first order y = d_z + hx d_x + hy d_y,
// hx and hy as the part gives them (eq. 5 in small-angle form).
TEST(HeadingMeasurement, TiltCouplingIsTheDerivativeOfTheAzimuth) {
  std::mt19937 rng(6);
  std::normal_distribution<double> n(0, 1);
  using H = HeadingMeasurement<double>;
  for (int trial = 0; trial < 50; ++trial) {
    const V3 h_true(20 * n(rng), 20 * n(rng), 40 * n(rng));
    H::Params p;
    p.declination = std::atan2(h_true.y(), h_true.x());
    p.error_scale = 0;
    const auto c = H::setup(p, 0.025);
    const V3 d(1e-5 * n(rng), 1e-5 * n(rng), 1e-5 * n(rng));
    H::State s;
    const auto out = H::update(
        p, c, s, V3(so3::exp<double>(-d).rotate(h_true)), [](double, double) { return 0.0; }, 100.0,
        0.025);
    ASSERT_TRUE(out.usable);
    const double linear = d.z() + out.hx * d.x() + out.hy * d.y();
    EXPECT_NEAR(out.y, linear,
                1e-3 * d.norm() * (1 + std::fabs(out.hx) + std::fabs(out.hy)) + 2e-6);
  }
}

TEST(HeadingMeasurement, SameInAnyUnit) {
  using H = HeadingMeasurement<double>;
  H::Params p;
  const auto c = H::setup(p, 0.025);
  H::State a, b;
  const V3 h(18, 7, 41);
  const auto ua = H::update(
      p, c, a, h, [](double, double) { return 1e-4; }, 100.0, 0.025);
  const auto ub = H::update(
      p, c, b, V3(h * 1000.0), [](double, double) { return 1e-4; }, 100.0, 0.025);
  EXPECT_DOUBLE_EQ(ua.y, ub.y);
  EXPECT_NEAR(ua.r, ub.r, 1e-12 * ua.r);
  EXPECT_DOUBLE_EQ(ua.hx, ub.hx);
}

// A heading 20 deg off in a field clean for long: weighted down, then lost (re-acquired) after
// about kLostTime; in a field disturbed lately, never lost.
TEST(HeadingMeasurement, APersistentlyWrongHeadingIsLostOnlyInACleanField) {
  using H = HeadingMeasurement<double>;
  H::Params p;
  const double di = 0.025;
  const auto c = H::setup(p, di);
  const V3 h = so3::exp<double>(V3(0, 0, deg2rad(20.0))).rotate(V3(20, 0, 40));
  for (double clean : {100.0, 10.0}) {
    H::State s;
    double lost_at = -1;
    // The noise of the field's direction without the robust weight: r = N^2 / dt |h|^2 / H^2.
    const double r_white = c.noise_var * h.squaredNorm() / (h.x() * h.x() + h.y() * h.y());
    double weight_factor = 0;
    for (double t = 0; t < 60 && lost_at < 0; t += di) {
      const auto out = H::update(
          p, c, s, h, [](double, double) { return 1e-6; }, clean, di);
      weight_factor = std::max(weight_factor, out.r / r_white);
      if (out.lost) lost_at = t;
    }
    EXPECT_GT(weight_factor, 10.0) << "a 20 deg innovation keeps too much weight";
    if (clean >= H::kLostCleanTime) {
      EXPECT_GT(lost_at, H::kLostTime - 2 * di);
      EXPECT_LT(lost_at, H::kLostTime + 3 * H::kInnovationTau);
    } else {
      EXPECT_LT(lost_at, 0.0);
    }
  }
}
