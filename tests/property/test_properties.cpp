// Property tests over many random draws: algebraic laws of the quaternion, Euler round trips over
// the whole range, frame conversions, metric invariances.
#include <gtest/gtest.h>

#include <random>

#include "azimuth/core/math/frames.hpp"
#include "azimuth/core/models/attitude.hpp"
#include "azimuth/eval/metrics.hpp"

using namespace azimuth;
using Q = Quaternion<double>;
using V = Vec3<double>;

namespace {
struct Gen {
  std::mt19937_64 rng{12345};
  std::normal_distribution<double> n{0, 1};
  std::uniform_real_distribution<double> u{-1, 1};
  Q quat() { return Q(n(rng), n(rng), n(rng), n(rng)).normalized(); }
  V vec() { return V(n(rng), n(rng), n(rng)); }
};
constexpr int kDraws = 5000;
}  // namespace

TEST(Property, QuaternionAlgebra) {
  Gen g;
  for (int i = 0; i < kDraws; ++i) {
    const Q a = g.quat(), b = g.quat(), c = g.quat();
    const V v = g.vec();
    EXPECT_TRUE(((a * b) * c).wxyz().isApprox((a * (b * c)).wxyz(), 1e-13));
    EXPECT_NEAR((a * b).norm(), 1.0, 1e-14);
    EXPECT_TRUE((a * b).rotate(v).isApprox(a.rotate(b.rotate(v)), 1e-12));
    EXPECT_NEAR(a.rotate(v).norm(), v.norm(), 1e-12);
    EXPECT_TRUE((a * a.conjugate()).wxyz().isApprox(Q::identity().wxyz(), 1e-14));
    EXPECT_TRUE((-a).rotate(v).isApprox(a.rotate(v), 1e-13));
    EXPECT_TRUE(Q::exp(a.log()).rotate(v).isApprox(a.rotate(v), 1e-11));
    EXPECT_TRUE(Q::fromRotationMatrix(a.toRotationMatrix()).rotate(v).isApprox(a.rotate(v), 1e-12));
  }
}

TEST(Property, EulerRoundTripOverTheWholeRange) {
  Gen g;
  for (int i = 0; i < kDraws; ++i) {
    const Q q = g.quat();
    const EulerZYX<double> e = eulerFromQuat(q);
    ASSERT_LE(std::fabs(e.pitch), kPi<double> / 2 + 1e-15);
    ASSERT_LE(std::fabs(e.yaw), kPi<double> + 1e-15);
    ASSERT_LE(std::fabs(e.roll), kPi<double> + 1e-15);
    const Q back = quatFromEuler(e);
    EXPECT_NEAR(std::fabs(back.wxyz().dot(q.wxyz())), 1.0, 1e-12);
    // Angles -> quaternion -> angles for angles drawn inside the principal range.
    const EulerZYX<double> a{kPi<double> * g.u(g.rng), 0.5 * kPi<double> * g.u(g.rng),
                             kPi<double> * g.u(g.rng)};
    const EulerZYX<double> b = eulerFromQuat(quatFromEuler(a));
    const double tol = 1e-12 / std::max(1e-4, std::cos(a.pitch));
    EXPECT_NEAR(b.pitch, a.pitch, 1e-12);
    EXPECT_NEAR(wrapPi(b.yaw - a.yaw), 0, tol);
    EXPECT_NEAR(wrapPi(b.roll - a.roll), 0, tol);
  }
}

TEST(Property, HeadingFromEqs1And2EqualsYawForAnyAttitude) {
  Gen g;
  const V h_n(22, 0, 41);
  for (int i = 0; i < kDraws; ++i) {
    const Q q = g.quat();
    const EulerZYX<double> e = eulerFromQuat(q);
    if (std::cos(e.pitch) < 1e-3) continue;
    const V h_b = q.conjugate().rotate(h_n);
    EXPECT_NEAR(wrapPi(magneticHeading(h_b, e.pitch, e.roll) - e.yaw), 0, 1e-9);
  }
}

TEST(Property, MetricsInvariances) {
  Gen g;
  for (int i = 0; i < kDraws; ++i) {
    const Q a = g.quat(), b = g.quat();
    const auto e = eval::orientationError(a, b);
    const auto e2 = eval::orientationError(-a, b);
    const auto e3 = eval::orientationError(a, -b);
    EXPECT_NEAR(e.total, e2.total, 1e-12);
    EXPECT_NEAR(e.heading, e3.heading, 1e-12);
    EXPECT_NEAR(e.inclination, e3.inclination, 1e-12);
    EXPECT_NEAR(e.total, (a * b.conjugate()).angle(), 1e-9);
    EXPECT_LE(e.inclination, e.total + 1e-12);
    // ENU and NED: converting both estimate and reference leaves the errors unchanged.
    const auto en =
        eval::orientationError(nedToFrame(a, NavFrame::kEnu), nedToFrame(b, NavFrame::kEnu));
    EXPECT_NEAR(en.total, e.total, 1e-12);
    EXPECT_NEAR(en.heading, e.heading, 1e-9);
  }
}
