#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "azimuth/core/filters/paper_qkf.hpp"

using namespace azimuth;
using Q = Quaternion<double>;
using V = Vec3<double>;

namespace {
const V kField(20, 0, 40);  // uT, NED, dip 63.4 deg
const V kUp(0, 0, -9.81);   // specific force at rest, NED

V accAt(const Q& q) {
  return q.conjugate().rotate(kUp);
}
V magAt(const Q& q) {
  return q.conjugate().rotate(kField);
}

bool isSymmetricPsd(const Mat4<double>& m, double tol) {
  if (!m.isApprox(m.transpose(), 1e-12) && (m - m.transpose()).norm() > 1e-15) return false;
  Eigen::SelfAdjointEigenSolver<Mat4<double>> es(m);
  return es.eigenvalues().minCoeff() > -tol;
}

PaperQkf<double> initialisedAt(const Q& q, PaperQkfParams<double> p = {}) {
  PaperQkf<double> f(p);
  f.update(V::Zero(), accAt(q), magAt(q), 0.0);
  return f;
}
}  // namespace

TEST(PaperQkf, InitialisesFromFirstAccMagSample) {
  const Q truth = quatFromEuler(1.2, 0.3, -0.5);
  PaperQkf<double> f;
  const auto flags = f.update(V::Zero(), accAt(truth), magAt(truth), 0.01);
  EXPECT_TRUE(flags & kStatusInitialised);
  EXPECT_FALSE(flags & kStatusNotInitialised);
  EXPECT_NEAR(std::fabs(f.quaternion().wxyz().dot(truth.wxyz())), 1.0, 1e-12);
  EXPECT_NEAR(f.heading(), 1.2, 1e-10);
}

TEST(PaperQkf, WaitsForAValidAccelerometerBeforeInitialising) {
  PaperQkf<double> f;
  const double nan = std::nan("");
  const auto flags = f.update(V::Zero(), V(nan, 0, 0), kField, 0.01);
  EXPECT_TRUE(flags & kStatusNotInitialised);
  EXPECT_TRUE(flags & kStatusAccMissing);
  EXPECT_FALSE(f.state().initialised);
}

TEST(PaperQkf, ProcessNoiseIsEq26AndSymmetricPsd) {
  PaperQkfParams<double> p;
  p.gyr_noise = 0.01;
  const Q q0 = quatFromEuler(0.3, -0.2, 0.9);
  PaperQkf<double> f = initialisedAt(q0, p);
  auto s = f.state();
  s.P.setZero();
  f.setState(s);
  const double dt = 0.01;
  f.predict(V::Zero(), dt);
  // With zero rate A = I, so P = Q = (dt/2)^2 sigma^2 Xi Xi^T = (dt sigma / 2)^2 (I - q q^T).
  const Vec4<double> v = q0.wxyz();
  const Mat4<double> expected =
      std::pow(dt * p.gyr_noise / 2, 2) * (Mat4<double>::Identity() - v * v.transpose());
  EXPECT_TRUE(f.state().P.isApprox(expected, 1e-9));
  EXPECT_TRUE(isSymmetricPsd(f.state().P, 1e-20));
}

TEST(PaperQkf, MeasurementCovarianceIsSymmetricPsdAndMatchesNumericalPropagation) {
  // R propagated analytically vs the covariance of the measured quaternion obtained by
  // numerically differentiating the whole measurement map (eqs. 9, 10, 1, 2, 27) with respect
  // to the accelerometer and magnetometer samples.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const double sa = 0.05, sm = 0.7, declination = 0.2;
  for (int i = 0; i < 200; ++i) {
    const Q truth = quatFromEuler(3.0 * u(rng), 1.3 * u(rng), 3.0 * u(rng));
    const V f_b = accAt(truth), h_b = magAt(truth);
    Q z;
    ASSERT_TRUE(attitudeFromAccMag(f_b, h_b, declination, z));
    Eigen::Matrix<double, 4, 3> ja, jm;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      V d = V::Zero();
      d(k) = h;
      Q a, b;
      attitudeFromAccMag(V(f_b + d), h_b, declination, a);
      attitudeFromAccMag(V(f_b - d), h_b, declination, b);
      if (a.wxyz().dot(z.wxyz()) < 0) a = -a;
      if (b.wxyz().dot(z.wxyz()) < 0) b = -b;
      ja.col(k) = (a.wxyz() - b.wxyz()) / (2 * h);
      attitudeFromAccMag(f_b, V(h_b + d), declination, a);
      attitudeFromAccMag(f_b, V(h_b - d), declination, b);
      if (a.wxyz().dot(z.wxyz()) < 0) a = -a;
      if (b.wxyz().dot(z.wxyz()) < 0) b = -b;
      jm.col(k) = (a.wxyz() - b.wxyz()) / (2 * h);
    }
    const Mat4<double> r_num = sa * sa * ja * ja.transpose() + sm * sm * jm * jm.transpose();
    const Tilt<double> t = tiltFromAccel(f_b);
    const V h_l = levelField(h_b, t.pitch, t.roll);
    const double hh = std::hypot(h_l.x(), h_l.y());
    const Mat4<double> r0 = PaperQkf<double>::measurementCovariance(z, sa, f_b.norm(), sm, hh,
                                                                    h_l.z() / hh, declination, 0);
    EXPECT_LT((r0 - r_num).norm(), 1e-6 * r_num.norm()) << i;
    const Mat4<double> r = PaperQkf<double>::measurementCovariance(z, sa, f_b.norm(), sm, hh,
                                                                   h_l.z() / hh, declination, 1);
    EXPECT_TRUE(isSymmetricPsd(r, 1e-15));
    Eigen::SelfAdjointEigenSolver<Mat4<double>> es(r);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);  // full rank with the radial variance
  }
}

TEST(PaperQkf, ExponentialPredictionIsExactForConstantRate) {
  const Q q0 = quatFromEuler(0.3, 0.4, -1.0);
  PaperQkf<double> f = initialisedAt(q0);
  const V w(0.7, -1.1, 2.3);
  const double dt = 0.01;
  for (int k = 0; k < 500; ++k) f.predict(w, dt);
  const Q exact = q0 * Q::exp(w * (500 * dt));
  EXPECT_LT((f.quaternion() * exact.conjugate()).angle(), 1e-11);
}

namespace {
// Exact attitude q(t) = qz(a t) * qx(b t); its body rate is R(qx(b t))^T (0, 0, a) + (b, 0, 0).
double predictionError(Propagation prop, double dt) {
  const double a = 1.3, b = 2.1, t_end = 2.0;
  auto truth = [&](double t) { return Q::exp(V(0, 0, a * t)) * Q::exp(V(b * t, 0, 0)); };
  auto rate = [&](double t) {
    return V(Q::exp(V(b * t, 0, 0)).conjugate().rotate(V(0, 0, a)) + V(b, 0, 0));
  };
  PaperQkfParams<double> p;
  p.propagation = prop;
  PaperQkf<double> f(p);
  auto s = f.state();
  s.q_nb = truth(0);
  s.initialised = s.heading_initialised = true;
  f.setState(s);
  const int n = static_cast<int>(std::lround(t_end / dt));
  for (int k = 0; k < n; ++k) f.predict(rate((k + 0.5) * dt), dt);  // midpoint rate
  return (f.quaternion() * truth(n * dt).conjugate()).angle();
}
}  // namespace

TEST(PaperQkf, PredictionConvergesToExactIntegrationOfAKnownRotation) {
  for (Propagation prop : {Propagation::kExponential, Propagation::kFirstOrder}) {
    const double e1 = predictionError(prop, 0.01), e2 = predictionError(prop, 0.005);
    EXPECT_LT(e1, 1e-3);
    // Second order globally: halving dt divides the error by about 4 (eq. 24's truncation is
    // radial to first order, so normalisation restores the exponential's order).
    EXPECT_GT(e1 / e2, 3.5) << static_cast<int>(prop);
    EXPECT_LT(e1 / e2, 4.5) << static_cast<int>(prop);
  }
}

TEST(PaperQkf, AlignsTheSignOfTheMeasuredQuaternion) {
  const Q truth = quatFromEuler(3.1, 0.1, 0.2);  // yaw near 180 deg: eq. 27 gives w ~ 0
  PaperQkf<double> f = initialisedAt(truth);
  auto s = f.state();
  s.q_nb = -s.q_nb;  // the same attitude
  f.setState(s);
  for (int i = 0; i < 50; ++i) f.update(V::Zero(), accAt(truth), magAt(truth), 0.01);
  EXPECT_LT((f.quaternion() * truth.conjugate()).angle(), 1e-9);
  EXPECT_LT(f.diagnostics().innovation.norm(), 1e-9);
}

TEST(PaperQkf, TiltOnlyUpdateWithoutMagnetometerLeavesHeadingAlone) {
  const Q truth = quatFromEuler(0.8, 0.2, -0.1);
  PaperQkf<double> f = initialisedAt(truth);
  // Start with a tilt error of 5 deg and a heading error of 10 deg, then feed acc only.
  auto s = f.state();
  s.q_nb = Q::exp(V(0, 0, deg2rad(10.0))) * Q::exp(V(deg2rad(5.0), 0, 0)) * truth;
  s.P = 1e-2 * (Mat4<double>::Identity() - s.q_nb.wxyz() * s.q_nb.wxyz().transpose());
  f.setState(s);
  const double nan = std::nan("");
  const Q start = f.quaternion();
  std::uint32_t flags = 0;
  for (int i = 0; i < 300; ++i) flags = f.update(V::Zero(), accAt(truth), V(nan, nan, nan), 0.01);
  EXPECT_TRUE(flags & kStatusMagMissing);
  EXPECT_TRUE(flags & kStatusTiltUpdate);
  EXPECT_FALSE(flags & kStatusHeadingUpdate);
  const Vec3<double> up_est = f.quaternion().rotate(accAt(truth));
  EXPECT_LT(std::acos(std::min(1.0, up_est.normalized().dot(V(0, 0, -1)))), deg2rad(0.05));
  // The correction turned the attitude about a horizontal axis only: nothing about the vertical.
  const V correction = (f.quaternion() * start.conjugate()).log();
  EXPECT_NEAR(rad2deg(correction.norm()), 5.0, 0.05);
  EXPECT_LT(rad2deg(std::fabs(correction.z())), 0.01);
}

TEST(PaperQkf, AccOnlyStartAdoptsTheHeadingOfTheFirstMagnetometerSample) {
  const Q truth = quatFromEuler(-2.0, 0.3, 0.4);
  const double nan = std::nan("");
  PaperQkf<double> f;
  auto flags = f.update(V::Zero(), accAt(truth), V(nan, nan, nan), 0.01);
  EXPECT_TRUE(flags & kStatusHeadingUnknown);
  flags = f.update(V::Zero(), accAt(truth), V(nan, nan, nan), 0.01);
  EXPECT_TRUE(flags & kStatusHeadingUnknown);
  flags = f.update(V::Zero(), accAt(truth), magAt(truth), 0.01);
  EXPECT_FALSE(flags & kStatusHeadingUnknown);
  EXPECT_LT((f.quaternion() * truth.conjugate()).angle(), 1e-9);
}

TEST(PaperQkf, MissingGyroPredictsZeroRateAndBadDtSkipsPrediction) {
  const Q truth = quatFromEuler(0.5, 0.1, 0.1);
  PaperQkf<double> f = initialisedAt(truth);
  const double nan = std::nan("");
  auto flags = f.update(V(nan, 0, 0), accAt(truth), magAt(truth), 0.01);
  EXPECT_TRUE(flags & kStatusGyrMissing);
  EXPECT_TRUE(f.quaternion().allFinite());
  flags = f.update(V(1, 1, 1), accAt(truth), magAt(truth), -0.01);
  EXPECT_TRUE(flags & kStatusBadDt);
  flags = f.update(V(1, 1, 1), accAt(truth), magAt(truth), nan);
  EXPECT_TRUE(flags & kStatusBadDt);
  EXPECT_LT((f.quaternion() * truth.conjugate()).angle(), 1e-6);
  flags = f.update(V::Zero(), V(nan, nan, nan), V(nan, nan, nan), 0.01);
  EXPECT_TRUE(flags & kStatusAccMissing);
  EXPECT_FALSE(flags & kStatusTiltUpdate);
  flags = f.update(V::Zero(), V::Zero(), magAt(truth), 0.01);  // free fall
  EXPECT_TRUE(flags & kStatusAccUnusable);
}

TEST(PaperQkf, ThroughThePitchSingularityTheQuaternionStaysContinuous) {
  // Pitch sweeps from 80 deg through 90 deg to 80 deg on the other side (roll flips by 180 deg):
  // the Euler angles jump as they must, the filter's quaternion follows the truth without NaN.
  PaperQkfParams<double> p;
  PaperQkf<double> f(p);
  const double dt = 0.005, rate = deg2rad(20.0);  // about body y
  Q truth = quatFromEuler(0.7, deg2rad(80.0), 0.1);
  f.update(V::Zero(), accAt(truth), magAt(truth), 0.0);
  double max_err = 0, max_step = 0;
  Q prev = f.quaternion();
  for (int k = 0; k < 200; ++k) {
    const V w(0, rate, 0);
    truth = truth * Q::exp(w * dt);
    f.update(w, accAt(truth), magAt(truth), dt);
    ASSERT_TRUE(f.quaternion().allFinite());
    const auto e = f.euler();
    ASSERT_TRUE(std::isfinite(e.yaw) && std::isfinite(e.pitch) && std::isfinite(e.roll));
    max_err = std::max(max_err, (f.quaternion() * truth.conjugate()).angle());
    max_step = std::max(max_step, (f.quaternion() * prev.conjugate()).angle());
    prev = f.quaternion();
  }
  EXPECT_LT(rad2deg(max_err), 1e-6);
  EXPECT_LT(max_step, 1.5 * rate * dt);                  // no jump: each step turns by about w dt
  EXPECT_LT(rad2deg(eulerFromQuat(truth).pitch), 81.0);  // it did pass the pole
}

TEST(PaperQkf, FloatAndDoubleAgree) {
  const Q truth = quatFromEuler(0.9, -0.3, 0.6);
  PaperQkf<double> fd;
  PaperQkf<float> ff;
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 1000; ++k) {
    const V g(0.01 * n(rng), 0.01 * n(rng), 0.01 * n(rng));
    const V a = accAt(truth) + 0.05 * V(n(rng), n(rng), n(rng));
    const V m = magAt(truth) + 0.5 * V(n(rng), n(rng), n(rng));
    fd.update(g, a, m, 0.01);
    ff.update(g.cast<float>(), a.cast<float>(), m.cast<float>(), 0.01f);
  }
  EXPECT_LT(rad2deg((fd.quaternion() * ff.quaternion().cast<double>().conjugate()).angle()), 0.01);
}
