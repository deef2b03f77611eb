// The SO(3) tangent-space helper against independent evidence: round trips, the rotation it
// represents, and its Jacobians against numerical derivatives, near identity and near pi.
#include <gtest/gtest.h>

#include <random>

#include "azimuth/core/math/so3.hpp"

using namespace azimuth;

namespace {
using V = Vec3<double>;
using Q = Quaternion<double>;

std::vector<V> tangents() {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  std::vector<V> out = {V::Zero(), V(1e-9, 0, 0), V(1e-5, -2e-5, 3e-6), V(0, 0, kPi<double> - 1e-6),
                        V(2.0, -1.0, 0.5).normalized() * (kPi<double> - 1e-3)};
  for (int i = 0; i < 30; ++i) {
    V v(n(rng), n(rng), n(rng));
    out.push_back(v.normalized() * (kPi<double> * 0.999 * std::fabs(std::sin(3.0 * i))));
  }
  return out;
}

Q randomQ(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Q(n(rng), n(rng), n(rng), n(rng)).normalized();
}
}  // namespace

TEST(So3, ExpIsTheRotationAboutTheAxisByTheAngle) {
  for (const V& d : tangents()) {
    const Q q = so3::exp(d);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    const double a = d.norm();
    if (a < 1e-12) continue;
    // Rotating a vector along the axis leaves it; one perpendicular turns by the angle.
    const V axis = d / a;
    EXPECT_LT((q.rotate(axis) - axis).norm(), 1e-12);
    V perp = axis.cross(V::UnitX());
    if (perp.norm() < 0.1) perp = axis.cross(V::UnitY());
    perp.normalize();
    const V r = q.rotate(perp);
    EXPECT_NEAR(std::acos(std::max(-1.0, std::min(1.0, r.dot(perp)))), a, 1e-7);
    EXPECT_GT(perp.cross(r).dot(axis), -1e-12);  // counter-clockwise about the axis
  }
}

TEST(So3, LogInvertsExp) {
  for (const V& d : tangents())
    EXPECT_LT((so3::log(so3::exp(d)) - d).norm(), 1e-9) << d.transpose();
  // q and -q: the same rotation vector.
  const Q q = so3::exp(V(0.3, -0.2, 0.1));
  EXPECT_LT((so3::log(-q) - so3::log(q)).norm(), 1e-15);
}

TEST(So3, FloatSeriesMatchesDouble) {
  for (const V& d : tangents()) {
    const Quaternion<float> qf = so3::exp(Vec3<float>(d.cast<float>()));
    const Q qd = so3::exp(d);
    EXPECT_LT((qf.cast<double>().wxyz() - qd.wxyz()).norm(), 3e-7) << d.transpose();
  }
}

TEST(So3, PlusAndMinusAreInverseOnTheirOwnSide) {
  std::mt19937 rng(3);
  for (const V& d : tangents()) {
    const Q q = randomQ(rng);
    EXPECT_LT((so3::lminus(so3::lplus(q, d), q) - d).norm(), 1e-9);
    EXPECT_LT((so3::rminus(so3::rplus(q, d), q) - d).norm(), 1e-9);
    // The sides differ: lplus perturbs in the frame q maps into, rplus in the frame it maps from,
    // so lplus(q, d) = rplus(q, R(q)^T d).
    const Q a = so3::lplus(q, d), b = so3::rplus(q, V(q.conjugate().rotate(d)));
    EXPECT_LT(std::min((a.wxyz() - b.wxyz()).norm(), (a.wxyz() + b.wxyz()).norm()), 1e-12);
  }
}

TEST(So3, JacobiansMatchNumericalDerivatives) {
  const double h = 1e-6;
  for (const V& d : tangents()) {
    if (d.norm() > kPi<double> - 0.05) continue;  // Log is not smooth at pi
    Mat3<double> jr, jl;
    for (int k = 0; k < 3; ++k) {
      V e = V::Zero();
      e(k) = h;
      // Exp(d + e) = Exp(d) Exp(Jr e) = Exp(Jl e) Exp(d)
      const V r = (so3::rminus(so3::exp(V(d + e)), so3::exp(d)) -
                   so3::rminus(so3::exp(V(d - e)), so3::exp(d))) /
                  (2 * h);
      const V l = (so3::lminus(so3::exp(V(d + e)), so3::exp(d)) -
                   so3::lminus(so3::exp(V(d - e)), so3::exp(d))) /
                  (2 * h);
      jr.col(k) = r;
      jl.col(k) = l;
    }
    EXPECT_LT((jr - so3::rightJacobian(d)).norm(), 1e-6) << d.transpose();
    EXPECT_LT((jl - so3::leftJacobian(d)).norm(), 1e-6) << d.transpose();
    EXPECT_LT(
        (so3::rightJacobian(d) * so3::rightJacobianInverse(d) - Mat3<double>::Identity()).norm(),
        1e-9);
    EXPECT_LT(
        (so3::leftJacobian(d) * so3::leftJacobianInverse(d) - Mat3<double>::Identity()).norm(),
        1e-9);
  }
}
