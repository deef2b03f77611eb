#include <gtest/gtest.h>

#include <random>

#include "azimuth/core/models/attitude.hpp"

using namespace azimuth;
using Q = Quaternion<double>;
using V = Vec3<double>;

namespace {
Mat3<double> rx(double a) {
  Mat3<double> m;
  m << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return m;
}
Mat3<double> ry(double a) {
  Mat3<double> m;
  m << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return m;
}
Mat3<double> rz(double a) {
  Mat3<double> m;
  m << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return m;
}
// Eq. 2 exactly as printed: five cases of arctan(h_y / h_x).
double eq2Literal(double hx, double hy) {
  const double pi = kPi<double>;
  if (hx > 0 && hy <= 0) return -std::atan(hy / hx);
  if (hx == 0 && hy < 0) return pi / 2;
  if (hx < 0) return pi - std::atan(hy / hx);
  if (hx == 0 && hy > 0) return 3 * pi / 2;
  return 2 * pi - std::atan(hy / hx);  // hx > 0, hy > 0
}
}  // namespace

TEST(Euler, Eq27IsTheZYXProductOfAxisRotations) {
  const double y = 0.7, p = -0.4, r = 2.1;
  const Q q = quatFromEuler(y, p, r);
  EXPECT_TRUE(q.toRotationMatrix().isApprox(rz(y) * ry(p) * rx(r), 1e-14));
  // The paper's C_n^b (eq. 23, scalar-last q1..q4) equals R(q_nb)^T.
  const double q1 = q.x, q2 = q.y, q3 = q.z, q4 = q.w;
  Mat3<double> c;
  c << q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4, 2 * (q1 * q2 + q3 * q4), 2 * (q1 * q3 - q2 * q4),
      2 * (q1 * q2 - q3 * q4), -q1 * q1 + q2 * q2 - q3 * q3 + q4 * q4, 2 * (q2 * q3 + q1 * q4),
      2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), -q1 * q1 - q2 * q2 + q3 * q3 + q4 * q4;
  EXPECT_TRUE(c.isApprox(q.toRotationMatrix().transpose(), 1e-14));
}

TEST(Euler, RoundTripNearThePoles) {
  for (double pitch_deg : {89.99, -89.99, 89.9999, -89.9999, 89.0, -89.0}) {
    for (double yaw_deg : {-170.0, -30.0, 0.0, 45.0, 179.0}) {
      for (double roll_deg : {-179.0, -60.0, 0.0, 10.0, 120.0}) {
        const EulerZYX<double> e{deg2rad(yaw_deg), deg2rad(pitch_deg), deg2rad(roll_deg)};
        const EulerZYX<double> b = eulerFromQuat(quatFromEuler(e));
        // Tolerance: cos(pitch) ~ 1.7e-6 at 89.9999 deg costs digits in yaw and roll.
        EXPECT_NEAR(rad2deg(b.pitch), pitch_deg, 1e-7);
        EXPECT_NEAR(rad2deg(wrapPi(b.yaw - e.yaw)), 0, 1e-6) << pitch_deg << " " << yaw_deg;
        EXPECT_NEAR(rad2deg(wrapPi(b.roll - e.roll)), 0, 1e-6);
      }
    }
  }
}

TEST(Euler, GimbalLockGivesFiniteAnglesOfTheSameRotation) {
  for (double s : {1.0, -1.0}) {
    const Q q = quatFromEuler(0.8, s * kPi<double> / 2, -0.3);
    const EulerZYX<double> e = eulerFromQuat(q);
    ASSERT_TRUE(std::isfinite(e.yaw) && std::isfinite(e.pitch) && std::isfinite(e.roll));
    EXPECT_NEAR(e.pitch, s * kPi<double> / 2, 1e-7);
    EXPECT_EQ(e.roll, 0.0);
    const Q back = quatFromEuler(e);
    EXPECT_NEAR(std::fabs(back.wxyz().dot(q.wxyz())), 1.0, 1e-12);
  }
}

TEST(Euler, JacobianOfEq27MatchesFiniteDifferences) {
  const double y = -2.2, p = 0.9, r = 0.35, h = 1e-6;
  const auto j = quatFromEulerJacobian(y, p, r);
  const auto fd = [&](int i) {
    double a[3] = {y, p, r}, b[3] = {y, p, r};
    a[i] += h;
    b[i] -= h;
    return Vec4<double>(
        (quatFromEuler(a[0], a[1], a[2]).wxyz() - quatFromEuler(b[0], b[1], b[2]).wxyz()) /
        (2 * h));
  };
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(j.col(i).isApprox(fd(i), 1e-8)) << i;
}

TEST(Attitude, TiltFromAccelRecoversPitchAndRollOverTheWholeRange) {
  const V f_n(0, 0, -9.81);  // specific force at rest, NED
  for (double p = -89.0; p <= 89.0; p += 11.0) {
    for (double r = -179.0; r <= 179.0; r += 17.0) {
      const Q q = quatFromEuler(0.4, deg2rad(p), deg2rad(r));
      const Tilt<double> t = tiltFromAccel(q.conjugate().rotate(f_n));
      EXPECT_NEAR(rad2deg(t.pitch), p, 1e-10);
      EXPECT_NEAR(rad2deg(wrapPi(t.roll - deg2rad(r))), 0, 1e-10);
    }
  }
  // The paper's Table 2 signs: A^b = (f_x, -f_y, -f_z)/g reads +1 on the axis pointing down.
  const Tilt<double> z_down = tiltFromAccel(V(0, 0, -9.81));
  EXPECT_NEAR(z_down.pitch, 0, 1e-15);
  EXPECT_NEAR(z_down.roll, 0, 1e-15);
  const Tilt<double> z_up = tiltFromAccel(V(0, 0, 9.81));  // BROAD at rest: roll 180 deg
  EXPECT_NEAR(std::fabs(z_up.roll), kPi<double>, 1e-15);
}

TEST(Attitude, Eqs1And2MatchTheRotationMatrixForRandomAttitudes) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const V h_n(20, 0, 40);  // magnetic north along x
  for (int i = 0; i < 2000; ++i) {
    const double y = kPi<double> * u(rng), p = 1.5 * u(rng), r = kPi<double> * u(rng);
    const Q q = quatFromEuler(y, p, r);
    const V h_b = q.conjugate().rotate(h_n);
    // Eq. 1 is Ry(pitch) Rx(roll) h_b, which equals Rz(yaw)^T h_n.
    const V h_l = levelField(h_b, p, r);
    EXPECT_TRUE(h_l.isApprox(rz(y).transpose() * h_n, 1e-12));
    EXPECT_NEAR(wrapPi(magneticHeading(h_b, p, r) - y), 0, 1e-12);
    // The four-quadrant form equals eq. 2's five cases.
    EXPECT_NEAR(headingFromLevelField(h_l), eq2Literal(h_l.x(), h_l.y()), 1e-12);
  }
  EXPECT_NEAR(headingFromLevelField(V(0, -1, 0)), kPi<double> / 2, 1e-15);
  EXPECT_NEAR(headingFromLevelField(V(0, 1, 0)), 3 * kPi<double> / 2, 1e-15);
  const double h0 = headingFromLevelField(V(1, -0.0, 0));
  EXPECT_GE(h0, 0.0);
  EXPECT_LT(h0, 2 * kPi<double>);
}

TEST(Attitude, Eq5MatchesFiniteDifferencesOfEqs1And2) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 500; ++i) {
    const double y = kPi<double> * u(rng), p = 1.2 * u(rng), r = 1.2 * u(rng);
    const double dip = 1.2 * u(rng);
    const V h_b = quatFromEuler(y, p, r).conjugate().rotate(V(1, 0, std::tan(dip)));
    const double h = 1e-6;
    const double dpsi_dth =
        wrapPi(magneticHeading(h_b, p + h, r) - magneticHeading(h_b, p - h, r)) / (2 * h);
    const double dpsi_dph =
        wrapPi(magneticHeading(h_b, p, r + h) - magneticHeading(h_b, p, r - h)) / (2 * h);
    EXPECT_NEAR(headingErrorFromTilt(y, p, r, dip, 1.0, 0.0), dpsi_dth, 1e-6);
    EXPECT_NEAR(headingErrorFromTilt(y, p, r, dip, 0.0, 1.0), dpsi_dph, 1e-6);
  }
  // At level attitude the general form reduces to the closed form, and the paper's printed
  // eq. 5 is that closed form with yaw counted from east (psi - 90 deg).
  for (double y : {0.0, 0.5, 2.0, -1.3}) {
    const double dip = deg2rad(62.0), dth = 1e-3, dph = -2e-3;
    const double general = headingErrorFromTilt(y, 0.0, 0.0, dip, dth, dph);
    EXPECT_NEAR(headingErrorFromTiltLevel(y, dip, dth, dph), general, 1e-12);
    const double ye = y - kPi<double> / 2;
    const double paper = -dth * std::tan(dip) * std::cos(ye) - dph * std::tan(dip) * std::sin(ye);
    EXPECT_NEAR(paper, general, 1e-12);
  }
}

TEST(Attitude, AccMagAttitudeEqualsTheTwoVectorSolution) {
  // The paper's route (Euler angles of eqs. 9, 10, 1, 2, then eq. 27) gives the TRIAD attitude:
  // gravity exact, field in the north-down plane, also within 0.01 deg of pitch +-90.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const V h_n(18, 0, 42), f_n(0, 0, -9.81);
  for (int i = 0; i < 1000; ++i) {
    double p = 1.55 * u(rng);
    if (i % 10 == 0) p = (i % 20 == 0 ? 1 : -1) * deg2rad(89.995);
    const Q truth = quatFromEuler(kPi<double> * u(rng), p, kPi<double> * u(rng));
    Q q;
    ASSERT_TRUE(
        attitudeFromAccMag(truth.conjugate().rotate(f_n), truth.conjugate().rotate(h_n), 0.0, q));
    EXPECT_NEAR(std::fabs(q.wxyz().dot(truth.wxyz())), 1.0, 1e-10) << i;
  }
  Q q;
  EXPECT_FALSE(attitudeFromAccMag(V(0, 0, 0), V(1, 0, 0), 0.0, q));
  EXPECT_FALSE(attitudeFromAccMag(V(0, 0, -9.8), V(0, 0, 40), 0.0, q));  // field vertical
}
