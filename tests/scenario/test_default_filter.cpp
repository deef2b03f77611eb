// The default filter (`qkf`) on simulated data with an exact reference: each fault found in the
// previous filter (issue 12's list) as a test, run through the filter registry as a user runs it,
// the consistency of its covariance (NEES and NIS against chi-square bounds), the independence of
// the magnetometer's unit and of the sample rate.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "azimuth/core/filters/madgwick.hpp"
#include "azimuth/core/filters/qkf.hpp"
#include "azimuth/eval/metrics.hpp"
#include "azimuth/run/any_filter.hpp"
#include "support/synthetic.hpp"

using namespace azimuth;

namespace {
using V = Vec3<double>;

struct Trace {
  std::vector<double> t;
  std::vector<eval::OrientationError> e;
  std::vector<std::uint32_t> flags;
  std::vector<Quaternion<double>> q;
  bool finite = true;
  double maxAfter(double t0, double eval::OrientationError::*m, double t1 = 1e300) const {
    double v = 0;
    for (size_t k = 0; k < t.size(); ++k)
      if (t[k] >= t0 && t[k] < t1) v = std::max(v, e[k].*m);
    return rad2deg(v);
  }
  bool anyFlag(std::uint32_t bit, double t0, double t1 = 1e300) const {
    for (size_t k = 0; k < t.size(); ++k)
      if (t[k] >= t0 && t[k] < t1 && (flags[k] & bit)) return true;
    return false;
  }
};

// Edits a sample before the filter sees it: (index, time, gyr, acc, mag, dt) -> keep?
using Edit = std::function<bool(size_t, double, V&, V&, V&, double&)>;

Trace fuse(const std::vector<synth::SyntheticSample>& xs, double rate,
           const std::map<std::string, double>& params = {}, const Edit& edit = {},
           const std::string& filter = "qkf") {
  auto f = run::makeFilter(filter, params);
  Trace r;
  double t_prev = 0;
  bool first = true;
  for (size_t k = 0; k < xs.size(); ++k) {
    V g = xs[k].gyr_b, a = xs[k].acc_b, m = xs[k].mag_b;
    double dt = first ? 0.0 : 1.0 / rate;
    if (edit && !edit(k, xs[k].t, g, a, m, dt)) continue;
    (void)t_prev;
    first = false;
    t_prev = xs[k].t;
    const std::uint32_t fl = f->update(g, a, m, dt);
    const Quaternion<double> q = f->quaternion();
    r.finite = r.finite && q.allFinite() && f->gyroBias().allFinite();
    r.t.push_back(xs[k].t);
    r.flags.push_back(fl);
    r.q.push_back(q);
    r.e.push_back(eval::orientationError(q, xs[k].q_nb));
  }
  return r;
}

synth::EulerTrajectory restThen(double rest_s, const synth::EulerTrajectory& motion) {
  return [=](double t) { return t < rest_s ? motion(0.0) : motion(t - rest_s); };
}

synth::SyntheticConfig config(double duration, double rate = 100) {
  return synth::typicalMems(duration, rate);
}
}  // namespace

// A one-sample 30 deg gyro glitch on a resting sensor turns the heading by 30 deg. The field stays
// clean, so the magnetometer's persistent 30 deg innovation means the heading is wrong: it is
// re-acquired (the previous filter kept the 30 deg for good: its gate rejected the field forever).
TEST(DefaultFilter, HeadingRecoversFromAGyroGlitch) {
  auto c = config(70);
  const auto xs = synth::simulate(synth::staticAttitude(40, 5, -10), c);
  const Trace r = fuse(xs, c.rate_hz, {}, [](size_t, double t, V& g, V&, V&, double&) {
    if (std::fabs(t - 20.0) < 0.005) g.z() += deg2rad(30.0) * 100;  // 30 deg in one 10 ms sample
    return true;
  });
  EXPECT_GT(r.maxAfter(20.0, &eval::OrientationError::heading, 21.0), 20.0);  // the glitch hit
  EXPECT_LT(r.maxAfter(45.0, &eval::OrientationError::heading), 1.0);
  EXPECT_TRUE(r.anyFlag(kStatusHeadingReacquired, 20.0, 45.0));
}

// A slow steady rotation about the vertical (0.5-2 deg/s) looks like a gyro bias to a gyro-only
// rest test; the field's direction turns with it, so it is not taken for rest for long (a few
// tenths of a degree of turn, within the rest test's tolerance, and the bias measurement then
// carries that much uncertainty), the rotation is not learnt as bias, and the heading follows
// (previously 56-175 deg off after 120 s: the rotation was learnt as bias).
TEST(DefaultFilter, SlowSteadyRotationIsNotLearntAsBias) {
  for (double rate_dps : {0.5, 1.0, 2.0}) {
    auto c = config(120);
    const auto motion = [rate_dps](double t) {
      return EulerZYX<double>{deg2rad(10.0 + rate_dps * t), deg2rad(3.0), deg2rad(-4.0)};
    };
    const auto xs = synth::simulate(restThen(5, motion), c);
    auto f = run::makeFilter("qkf");
    long rest = 0, samples = 0;
    eval::OrientationError worst;
    for (size_t k = 0; k < xs.size(); ++k) {
      const auto fl = f->update(xs[k].gyr_b, xs[k].acc_b, xs[k].mag_b, k ? 0.01 : 0.0);
      if (xs[k].t > 8) {
        rest += (fl & kStatusRest) != 0;
        ++samples;
      }
      if (xs[k].t > 15)
        worst.heading =
            std::max(worst.heading, eval::orientationError(f->quaternion(), xs[k].q_nb).heading);
    }
    EXPECT_LT(rest, samples / 10) << rate_dps;
    // Not the rotation (learnt, it would be off by rate_dps): at most a quarter of it.
    EXPECT_LT(rad2deg(std::fabs(f->gyroBias().z() - c.gyr_bias.z())), 0.25 * rate_dps) << rate_dps;
    EXPECT_LT(rad2deg(worst.heading), 2.0) << rate_dps;
  }
}

// A 0.1-0.2 s gyro dropout (NaN) while turning: the attitude is carried with the last rate and
// becomes uncertain, and the sensors pull it back (previously the acceleration hold engaged for
// 30 s: 11-21 deg).
TEST(DefaultFilter, GyroDropoutWhileTurningIsBridged) {
  for (double gap : {0.1, 0.2}) {
    auto c = config(60);
    const auto xs = synth::simulate(restThen(5, synth::smoothRotation(30, 30, 40)), c);
    const Trace r = fuse(xs, c.rate_hz, {}, [gap](size_t, double t, V& g, V&, V&, double&) {
      if (t >= 25.0 && t < 25.0 + gap) g.setConstant(std::nan(""));
      return true;
    });
    EXPECT_TRUE(r.anyFlag(kStatusGyrMissing, 25.0, 25.3));
    EXPECT_LT(r.maxAfter(24.0, &eval::OrientationError::inclination), 2.0) << gap;
    EXPECT_LT(r.maxAfter(35.0, &eval::OrientationError::inclination), 0.5) << gap;
    EXPECT_LT(r.maxAfter(40.0, &eval::OrientationError::heading), 1.0) << gap;
  }
}

// One second of rows missing while turning: flagged as a gap; the rotation over it is bridged with
// the rates at its two ends and the attitude re-acquired within seconds, and the field's offset
// is not mistaken for a magnet (previously 12-20 deg for 60 s, and "hard iron" to the end).
TEST(DefaultFilter, MissingRowsWhileTurningAreAGap) {
  auto c = config(80);
  const auto xs = synth::simulate(restThen(5, synth::smoothRotation(30, 30, 40)), c);
  const Trace r = fuse(xs, c.rate_hz, {}, [](size_t, double t, V&, V&, V&, double& dt) {
    if (t >= 30.0 && t < 31.0) return false;  // lost
    if (std::fabs(t - 31.0) < 0.005) dt = 1.0 + 0.01;
    return true;
  });
  EXPECT_TRUE(r.anyFlag(kStatusGap, 31.0, 31.02));
  EXPECT_LT(r.maxAfter(40.0, &eval::OrientationError::inclination), 1.0);
  EXPECT_LT(r.maxAfter(45.0, &eval::OrientationError::heading), 2.0);
  EXPECT_FALSE(r.anyFlag(kStatusHardIron, 36.0));
}

// One update with a subnormal (or zero, negative, huge) dt: refused and flagged, the state stays
// finite (previously P, then q, became NaN for good).
TEST(DefaultFilter, AbsurdTimeStepsAreRefusedAndHarmless) {
  for (double bad : {1e-310, 0.0, -0.01, 1e308, std::nan("")}) {
    auto c = config(30);
    const auto xs = synth::simulate(restThen(5, synth::smoothRotation(30, 30, 20)), c);
    const Trace r = fuse(xs, c.rate_hz, {}, [bad](size_t k, double, V&, V&, V&, double& dt) {
      if (k == 1000) dt = bad;
      return true;
    });
    EXPECT_TRUE(r.finite) << bad;
    if (bad != 0.0) {
      EXPECT_TRUE(r.flags[1000] & kStatusBadDt) << bad;
    }
    EXPECT_LT(r.maxAfter(15.0, &eval::OrientationError::total), 1.0) << bad;
  }
}

// A parameter outside its range is refused by name, in the core (validate) and by the registry
// (previously rest_min_time = 0 made every sample rest: 130 deg).
TEST(DefaultFilter, ParametersOutsideTheirRangeAreRefused) {
  QkfParams<double> p;
  EXPECT_TRUE(validateParams(p).ok());
  p.rest_min_time = 0;
  const ParamCheck c = validateParams(p);
  ASSERT_FALSE(c.ok());
  EXPECT_STREQ(QkfParams<double>::table()[static_cast<size_t>(c.index)].name, "rest_min_time");
  EXPECT_THROW(run::makeFilter("qkf", {{"rest_min_time", 0.0}}), std::invalid_argument);
  for (const auto& f : run::availableFilters())
    for (const auto& info : f.params)
      EXPECT_NO_THROW(run::makeFilter(f.name, {{info.name, info.default_value}})) << f.name;
}

// The filter itself refuses them, without exceptions (firmware): constructed or set with a
// parameter out of range, it keeps the parameters it had (the defaults at construction), names
// the parameter in paramCheck() and flags every update until valid ones are set.
TEST(DefaultFilter, TheFilterRefusesParametersOutOfRangeAndSaysSo) {
  QkfParams<double> bad;
  bad.rest_min_time = 0;
  Qkf<double> f(bad);
  ASSERT_FALSE(f.paramCheck().ok());
  EXPECT_STREQ(QkfParams<double>::table()[static_cast<size_t>(f.paramCheck().index)].name,
               "rest_min_time");
  EXPECT_EQ(f.params().rest_min_time, QkfParams<double>().rest_min_time);
  const V g(0, 0, 0), a(0, 0, -9.81), m(20, 0, 40);
  EXPECT_TRUE(f.update(g, a, m, 0.0) & kStatusParamsRefused);
  EXPECT_TRUE(f.update(g, a, m, 0.01) & kStatusParamsRefused);
  QkfParams<double> good;
  good.rest_min_time = 3;
  EXPECT_TRUE(f.setParams(good).ok());
  EXPECT_EQ(f.params().rest_min_time, 3.0);
  EXPECT_FALSE(f.update(g, a, m, 0.01) & kStatusParamsRefused);
  bad.rest_min_time = 3;
  bad.gyr_noise = -1;
  EXPECT_EQ(f.setParams(bad).error, ParamError::kOutOfRange);
  EXPECT_EQ(f.params().gyr_noise, good.gyr_noise);  // kept
  EXPECT_TRUE(f.update(g, a, m, 0.01) & kStatusParamsRefused);
  // Every filter of the core alike.
  MadgwickParams<double> mp;
  mp.beta = -1;
  Madgwick<double> mg(mp);
  EXPECT_FALSE(mg.paramCheck().ok());
  EXPECT_EQ(mg.params().beta, MadgwickParams<double>().beta);
  EXPECT_TRUE(mg.update(g, a, m, 0.0) & kStatusParamsRefused);
  for (const auto& info : run::availableFilters())  // every filter's defaults are valid
    EXPECT_FALSE(run::makeFilter(info.name)->update(g, a, m, 0.0) & kStatusParamsRefused)
        << info.name;
}

// Corrupt first accelerometer samples, then rest: within 3 s the tilt is within 1 deg
// (previously a hold latched from 1 s on and the tilt stayed 37 deg off for 30 s).
TEST(DefaultFilter, CorruptFirstSamplesCannotPoisonTheStart) {
  for (int corrupt : {1, 2, 5}) {
    auto c = config(20);
    const auto xs = synth::simulate(synth::staticAttitude(120, 10, -20), c);
    const Trace r = fuse(xs, c.rate_hz, {}, [corrupt](size_t k, double, V&, V& a, V&, double&) {
      if (static_cast<int>(k) < corrupt) a = V(30, -20, 5);
      return true;
    });
    EXPECT_LT(r.maxAfter(3.0, &eval::OrientationError::inclination), 1.0) << corrupt;
    EXPECT_LT(r.maxAfter(8.0, &eval::OrientationError::heading), 1.0) << corrupt;
  }
}

// The same recording with the magnetometer in nT (x 1000) and in "normalised" units (/ 50 uT):
// the filter uses only directions and norms relative to the learnt one, so the orientation is the
// same to 0.01 deg.
TEST(DefaultFilter, TheMagnetometersUnitDoesNotMatter) {
  auto c = config(90);
  c.mag_disturbance_n = V(15, -10, 5);  // a disturbance, so the relative tests are exercised
  c.disturbance_start_s = 40;
  c.disturbance_end_s = 50;
  const auto xs = synth::simulate(restThen(5, synth::smoothRotation(40, 40, 30)), c);
  const Trace ut = fuse(xs, c.rate_hz);
  for (double scale : {1000.0, 1.0 / 50.0}) {
    const Trace other = fuse(xs, c.rate_hz, {}, [scale](size_t, double, V&, V&, V& m, double&) {
      m *= scale;
      return true;
    });
    double worst = 0;
    for (size_t k = 0; k < ut.q.size(); ++k)
      worst = std::max(worst, eval::orientationError(ut.q[k], other.q[k]).total);
    EXPECT_LT(rad2deg(worst), 0.01) << scale;
  }
}

// The same motion at 50-1000 Hz with the same sensor (noise densities): the accuracy does not
// depend on the rate (the coefficients and the measurement intervals follow it).
// The same motion and the same sensor (the same noise densities) sampled at 50 Hz to 1 kHz: the
// measurement intervals average k samples into one, which for white noise is the information of
// the k samples, so the accuracy does not depend on the rate. The RMSE of each rate, averaged
// over 4 noise seeds, is within 0.5 deg, and no rate is more than 40 % from the mean of all.
TEST(DefaultFilter, AccuracyIsTheSameAtEveryRate) {
  std::vector<double> rmse;
  for (double rate : {50.0, 100.0, 286.0, 1000.0}) {
    double sum = 0;
    for (unsigned seed = 1; seed <= 4; ++seed) {
      auto c = config(60, rate);
      c.seed = seed;
      const auto xs = synth::simulate(restThen(5, synth::smoothRotation(40, 40, 30)), c);
      const Trace r = fuse(xs, rate);
      eval::ErrorStats s;
      for (size_t k = 0; k < r.t.size(); ++k)
        if (r.t[k] > 10) s.add(r.e[k]);
      sum += rad2deg(s.rmse().total) / 4;
    }
    rmse.push_back(sum);
    EXPECT_LT(rmse.back(), 0.5) << rate;
  }
  double mean = 0;
  for (double e : rmse) mean += e / static_cast<double>(rmse.size());
  for (std::size_t i = 0; i < rmse.size(); ++i)
    EXPECT_NEAR(rmse[i], mean, 0.3 * mean)
        << "rate " << i << ": " << rmse[i] << " deg against a mean of " << mean;
}

// Timestamp jitter (dt varying by 20 %) is not a gap and costs nothing.
TEST(DefaultFilter, TimestampJitterIsTolerated) {
  auto c = config(60);
  const auto xs = synth::simulate(restThen(5, synth::smoothRotation(40, 40, 30)), c);
  const Trace r = fuse(xs, c.rate_hz, {}, [](size_t k, double, V&, V&, V&, double& dt) {
    if (k > 0) dt *= 1.0 + 0.2 * std::sin(0.7 * static_cast<double>(k));
    return true;
  });
  EXPECT_FALSE(r.anyFlag(kStatusGap, 0.0));
  EXPECT_LT(r.maxAfter(10.0, &eval::OrientationError::inclination), 1.0);
}

// A gyro clipped at its range during fast turns: detected (here from its plateaus, no range
// given), flagged, and the attitude comes back after each clipped stretch.
TEST(DefaultFilter, GyroSaturationIsDetectedAndBridged) {
  auto c = config(60, 200);
  const auto fast = [](double t) {  // peaks of about 250 deg/s about z
    return EulerZYX<double>{wrapPi(2.5 * std::sin(1.8 * t)), deg2rad(20) * std::sin(0.5 * t),
                            deg2rad(15) * std::sin(0.3 * t)};
  };
  const auto xs = synth::simulate(restThen(5, fast), c);
  const double range = deg2rad(150.0);
  const Trace r = fuse(xs, c.rate_hz, {}, [range](size_t, double, V& g, V&, V&, double&) {
    for (int i = 0; i < 3; ++i) g(i) = std::max(-range, std::min(range, g(i)));
    return true;
  });
  EXPECT_TRUE(r.anyFlag(kStatusGyrSaturated, 5.0));
  EXPECT_LT(r.maxAfter(10.0, &eval::OrientationError::inclination), 3.0);
  // With the range stated, the same.
  const Trace stated = fuse(xs, c.rate_hz, {{"gyr_range_deg", 150.0}},
                            [range](size_t, double, V& g, V&, V&, double&) {
                              for (int i = 0; i < 3; ++i)
                                g(i) = std::max(-range, std::min(range, g(i)));
                              return true;
                            });
  EXPECT_TRUE(stated.anyFlag(kStatusGyrSaturated, 5.0));
  EXPECT_LT(stated.maxAfter(10.0, &eval::OrientationError::inclination), 3.0);
}

// Continuous motion for a long time (3 million updates, 8.3 h at 100 Hz): the bias's variance
// stays bounded by its prior (Gauss-Markov), and float follows double.
TEST(DefaultFilter, LongContinuousMotionStaysBoundedInFloatAndDouble) {
  Qkf<double> d;
  Qkf<float> f;
  const double dt = 0.01;
  const V h_n(20, 0, 40), g_n(0, 0, -9.80665);
  // A rotation at 30 deg/s about an axis that wanders slowly: no rest. The truth is integrated
  // exactly from the rate the gyro reports.
  Quaternion<double> q = Quaternion<double>::identity();
  double worst = 0, worst_truth = 0;
  for (long k = 0; k < 3000000; ++k) {
    const double t = static_cast<double>(k) * dt;
    const V w = V(std::sin(1e-2 * t), std::cos(7e-3 * t), 0.5).normalized() * deg2rad(30.0);
    if (k > 0) q = (q * Quaternion<double>::exp(w * dt)).normalized();
    const V a = q.conjugate().rotate(g_n), m = q.conjugate().rotate(h_n);
    d.update(w, a, m, k ? dt : 0.0);
    f.update(w.cast<float>(), a.cast<float>(), m.cast<float>(), k ? float(dt) : 0.0f);
    if (k % 100000 == 99999) {
      EXPECT_LE(d.biasSigma().maxCoeff(), d.params().bias_sigma * 1.0001);
      worst = std::max(worst,
                       eval::orientationError(d.quaternion(), f.quaternion().cast<double>()).total);
      worst_truth = std::max(worst_truth, eval::orientationError(d.quaternion(), q).total);
    }
  }
  EXPECT_TRUE(d.quaternion().allFinite() && f.quaternion().allFinite());
  std::printf("3e6 updates: float vs double %.4f deg, double vs truth %.4f deg (largest)\n",
              rad2deg(worst), rad2deg(worst_truth));
  EXPECT_LT(rad2deg(worst), 0.05);
  EXPECT_LT(rad2deg(worst_truth), 0.2);
}

// The covariance means what a Kalman filter's covariance means. With the sensors the filter's
// model describes (white noise of the stated densities, a constant bias, no linear acceleration,
// a clean field) and the filter told so (no scale-error noise, no bias drift, the robust weights
// that model non-white errors off), the normalised estimation error squared averaged over
// Monte-Carlo runs lies within the two-sided 99 % chi-square band of its 6 degrees of freedom once
// the start-up has passed, and the heading's normalised innovation averages 1 (1 dof). (The tilt's
// innovation is of a low-passed signal: its spread is below its white-equivalent variance by
// design, docs/qkf.md.) With the default parameters the covariance is only more conservative.
TEST(DefaultFilter, CovarianceIsConsistentNeesAndNis) {
  const int runs = 24;
  const std::vector<double> times = {180, 210, 240, 270, 300, 330};
  auto nees = [&](const std::map<std::string, double>& extra, std::vector<double>& per_time,
                  double& nis_mean) {
    per_time.assign(times.size(), 0.0);
    double nis = 0;
    long nis_n = 0;
    for (int seed = 1; seed <= runs; ++seed) {
      auto c = config(times.back() + 1);
      c.seed = static_cast<unsigned>(seed);
      const auto xs = synth::simulate(synth::smoothRotation(40, 40, 30), c);
      QkfParams<double> p;
      for (const auto& [k, v] : extra) EXPECT_TRUE(setParam(p, k.c_str(), v).ok()) << k;
      Qkf<double> f(p);
      size_t slot = 0;
      for (size_t k = 0; k < xs.size(); ++k) {
        const double before = f.state().kf.heading_nis;
        f.update(xs[k].gyr_b, xs[k].acc_b, xs[k].mag_b, k ? 0.01 : 0.0);
        const auto& kf = f.state().kf;
        if (xs[k].t > times.front() && kf.heading_nis != before) {
          nis += kf.heading_nis;
          ++nis_n;
        }
        if (slot < times.size() && xs[k].t >= times[slot]) {
          Eigen::Matrix<double, 6, 1> x;
          x << so3::lminus(xs[k].q_nb, f.quaternion()), V(c.gyr_bias - f.bias());
          Eigen::Matrix<double, 6, 6> P;
          P << kf.A, kf.B, kf.B.transpose(), kf.C;
          per_time[slot] += x.dot(P.ldlt().solve(x)) / runs;
          ++slot;
        }
      }
    }
    nis_mean = nis / static_cast<double>(nis_n);
  };
  std::vector<double> model, defaults;
  double nis_model = 0, nis_defaults = 0;
  nees({{"heading_error_deg", 0.0},
        {"acc_rejection", 0.0},
        {"gyr_scale_noise", 0.0},
        {"bias_drift_deg", 0.0}},
       model, nis_model);
  nees({}, defaults, nis_defaults);
  // Mean of `runs` chi-square(6) / runs, chi2(144) / 24 for runs = 24: its 99 % band is
  // [4.34, 7.98], its 95 % band [4.69, 7.46]; the bounds below, [4.34, 7.91], were once taken for
  // the 95 % band (measured mean: 7.06).
  double mean = 0;
  for (size_t i = 0; i < times.size(); ++i) {
    std::printf("NEES at %.0f s: %.2f (model), %.2f (defaults)\n", times[i], model[i], defaults[i]);
    mean += model[i] / static_cast<double>(times.size());
    EXPECT_LT(model[i], 7.91 * 1.3) << times[i];  // single instants: wider
    EXPECT_LT(defaults[i], 7.91 * 1.3) << times[i];
  }
  EXPECT_GT(mean, 4.34);
  EXPECT_LT(mean, 7.91);
  // The heading's normalised innovation (1 dof, thousands of them): its mean within 5 % of 1.
  std::printf("heading NIS: %.3f (model), %.3f (defaults)\n", nis_model, nis_defaults);
  EXPECT_NEAR(nis_model, 1.0, 0.05);
  EXPECT_LT(nis_defaults, 1.05);
}

// The rest measurement's noise (issue 24.5): a rest segment's mean gyro has the variance N^2 / T
// of its whole duration T. Over a long rest the bias estimate's normalised error squared (3 dof),
// averaged over Monte-Carlo runs, stays within the 95 % chi-square band at 286 Hz and 1 kHz; with
// the noise of one interval instead of the segment it would be over-confident by the number of
// intervals in a segment (8 at 286 Hz, 25 at 1 kHz). This test also found the tilt updates
// learning the bias at rest beside the rest measurement: the same gyro noise counted twice, the
// horizontal bias over-confident by about 2 (NEES 5-6.4).
TEST(DefaultFilter, LongRestBiasIsConsistentAt286HzAnd1kHz) {
  const int runs = 24;
  const std::vector<double> times = {60, 90, 120};
  for (double rate : {2000.0 / 7.0, 1000.0}) {
    std::vector<double> per_time(times.size(), 0.0);
    for (int seed = 1; seed <= runs; ++seed) {
      auto c = config(times.back() + 1, rate);
      c.seed = static_cast<unsigned>(seed);
      const auto xs = synth::simulate(synth::staticAttitude(30, 10, -20), c);
      QkfParams<double> p;
      for (const char* k :
           {"heading_error_deg", "acc_rejection", "gyr_scale_noise", "bias_drift_deg"})
        EXPECT_TRUE(setParam(p, k, 0.0).ok()) << k;
      Qkf<double> f(p);
      size_t slot = 0;
      for (size_t k = 0; k < xs.size() && slot < times.size(); ++k) {
        f.update(xs[k].gyr_b, xs[k].acc_b, xs[k].mag_b, k ? 1.0 / rate : 0.0);
        if (xs[k].t < times[slot]) continue;
        const V e = c.gyr_bias - f.bias();
        per_time[slot++] += e.dot(f.state().kf.C.ldlt().solve(e)) / runs;
      }
    }
    // Mean of 24 chi-square(3) / 24: the 95 % band is chi2(72) / 24 = [2.10, 4.06].
    double mean = 0;
    for (size_t i = 0; i < times.size(); ++i) {
      std::printf("%.0f Hz: bias NEES at %.0f s of rest %.2f\n", rate, times[i], per_time[i]);
      EXPECT_LT(per_time[i], 4.06 * 1.3) << rate << " Hz, " << times[i] << " s";
      mean += per_time[i] / static_cast<double>(times.size());
    }
    EXPECT_GT(mean, 2.10) << rate;
    EXPECT_LT(mean, 4.06) << rate;
  }
}

// A 2 s dropout while turning at about 5 rad/s (issue 24.3): nothing is extrapolated across it
// (the trapezoid of the end rates over 2 s would be about 600 deg), the attitude is re-acquired
// from the sensors, and within 5 s it is back within 1 deg of the run without the dropout.
TEST(DefaultFilter, TwoSecondDropoutWhileTurningFastIsBackWithinFiveSeconds) {
  const double rate = 2000.0 / 7.0;
  auto c = config(50, rate);
  const auto xs = synth::simulate(restThen(5, synth::smoothRotation(30, 30, 286)), c);
  const Trace clean = fuse(xs, rate);
  const Trace cut = fuse(xs, rate, {}, [rate](size_t, double t, V&, V&, V&, double& dt) {
    if (t >= 30.0 && t < 32.0) return false;  // lost
    if (t >= 32.0 && t < 32.0 + 0.5 / rate) dt = 2.0 + 1.0 / rate;
    return true;
  });
  EXPECT_TRUE(cut.anyFlag(kStatusGap, 32.0, 32.01));
  double worst = 0, peak = 0, last_off = 0;  // last_off: the last time more than 1 deg off
  size_t j = 0;
  for (size_t k = 0; k < cut.t.size(); ++k) {
    while (j < clean.t.size() && clean.t[j] < cut.t[k]) ++j;
    if (j >= clean.t.size()) break;
    const double d = eval::orientationError(cut.q[k], clean.q[j]).total;
    (cut.t[k] >= 37.0 ? worst : peak) = std::max(cut.t[k] >= 37.0 ? worst : peak, d);
    if (d > deg2rad(1.0)) last_off = cut.t[k];
  }
  std::printf(
      "2 s dropout: largest difference from the clean run %.1f deg in the first 5 s, %.2f "
      "deg after; within 1 deg from %.2f s after the gap on\n",
      rad2deg(peak), rad2deg(worst), last_off - 32.0);
  EXPECT_GT(rad2deg(peak), 1.0);  // the dropout did matter
  EXPECT_LT(rad2deg(worst), 1.0);
}

// A logger that delivers a 125 Hz sensor in bursts (issue 24.3): stamps as the rows arrive, a
// stall of 0.3 s then rows 2 ms apart, while the sensor sampled at its rate. Read with these
// stamps the error is within 10 % of the same file read at its nominal rate (the filter before
// treated each stall as a gap and each burst as a rate change: a factor of 3-4).
TEST(DefaultFilter, BurstStampsCostAtMostTenPercent) {
  const double rate = 125;
  auto c = config(90, rate);
  const auto xs = synth::simulate(restThen(5, synth::smoothRotation(40, 40, 60)), c);
  const Trace fixed = fuse(xs, rate);
  const int block = 50;  // 0.4 s of samples: a stall, then 49 rows 2 ms apart
  const Trace burst = fuse(xs, rate, {}, [&](size_t k, double t, V&, V&, V&, double& dt) {
    if (k == 0 || t < 2.0) return true;  // regular stamps at first
    dt = (k % block == 0) ? double(block) / rate - (block - 1) * 0.002 : 0.002;
    return true;
  });
  auto rmse = [](const Trace& r) {
    double s = 0;
    long n = 0;
    for (size_t k = 0; k < r.t.size(); ++k)
      if (r.t[k] > 10) {
        s += r.e[k].total * r.e[k].total;
        ++n;
      }
    return rad2deg(std::sqrt(s / static_cast<double>(n)));
  };
  std::printf("125 Hz in bursts: %.3f deg, at the nominal rate %.3f deg\n", rmse(burst),
              rmse(fixed));
  EXPECT_FALSE(burst.anyFlag(kStatusGap, 2.0));
  EXPECT_LT(rmse(burst), 1.1 * rmse(fixed));
}
