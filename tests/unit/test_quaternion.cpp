#include <gtest/gtest.h>

#include "azimuth/core/math/frames.hpp"
#include "azimuth/core/math/quaternion.hpp"

using azimuth::Quaternion;
using Q = Quaternion<double>;
using V = azimuth::Vec3<double>;

namespace {
void expectQuatNear(const Q& a, const Q& b, double tol) {
  EXPECT_NEAR(a.w, b.w, tol);
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}
}  // namespace

TEST(Quaternion, HamiltonUnitsMultiplyAsIJK) {
  const Q i(0, 1, 0, 0), j(0, 0, 1, 0), k(0, 0, 0, 1);
  expectQuatNear(i * j, k, 0);
  expectQuatNear(j * k, i, 0);
  expectQuatNear(k * i, j, 0);
  expectQuatNear(i * i, Q(-1, 0, 0, 0), 0);
  expectQuatNear(i * j * k, Q(-1, 0, 0, 0), 0);
}

TEST(Quaternion, RotationAboutZTurnsXIntoY) {
  // Active rotation: v_n = q_nb * v_b * q_nb^-1; +90 deg about z takes x onto y.
  const Q q = Q::fromAxisAngle(V::UnitZ(), azimuth::kPi<double> / 2);
  const V v = q.rotate(V::UnitX());
  EXPECT_NEAR(v.x(), 0, 1e-15);
  EXPECT_NEAR(v.y(), 1, 1e-15);
  EXPECT_NEAR(v.z(), 0, 1e-15);
  // rotate() equals the sandwich product.
  const V u(0.3, -1.2, 2.0);
  const Q s = q * Q(0, u.x(), u.y(), u.z()) * q.conjugate();
  const V r = q.rotate(u);
  EXPECT_NEAR(s.w, 0, 1e-15);
  EXPECT_NEAR(s.x, r.x(), 1e-14);
  EXPECT_NEAR(s.y, r.y(), 1e-14);
  EXPECT_NEAR(s.z, r.z(), 1e-14);
}

TEST(Quaternion, MatricesOfMultiplication) {
  const Q p = Q(0.3, -0.5, 0.1, 0.8).normalized(), q = Q(-0.2, 0.4, 0.7, -0.1).normalized();
  EXPECT_TRUE((azimuth::leftMatrix(p) * q.wxyz()).isApprox((p * q).wxyz(), 1e-14));
  EXPECT_TRUE((azimuth::rightMatrix(q) * p.wxyz()).isApprox((p * q).wxyz(), 1e-14));
  const V u(0.7, -0.2, 1.1);
  const Q pu(0, u.x(), u.y(), u.z());
  EXPECT_TRUE((azimuth::xiMatrix(q) * u).isApprox((q * pu).wxyz(), 1e-14));
  EXPECT_TRUE((azimuth::psiMatrix(q) * u).isApprox((pu * q).wxyz(), 1e-14));
}

TEST(Quaternion, RotationMatrixRoundTripAndAgreement) {
  const Q q = Q(0.1, -0.7, 0.3, 0.6).normalized();
  const auto R = q.toRotationMatrix();
  const V u(1.5, -0.3, 0.2);
  EXPECT_TRUE((R * u).isApprox(q.rotate(u), 1e-14));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  const Q back = Q::fromRotationMatrix(R);
  const double s = back.wxyz().dot(q.wxyz()) < 0 ? -1 : 1;
  EXPECT_TRUE((s * back.wxyz()).isApprox(q.wxyz(), 1e-14));
}

TEST(Quaternion, ExpLogRoundTrip) {
  for (const V& r : {V(0.1, -0.2, 0.3), V(1e-9, 0, -2e-9), V(2.0, 1.0, -1.5), V(0, 0, 0)}) {
    const Q q = Q::exp(r);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_TRUE(q.log().isApprox(r, 1e-12) || r.norm() == 0.0);
    EXPECT_NEAR(q.angle(), r.norm(), 1e-12);
  }
}

// renormalized(), the strapdown's: equals normalized() to the rounding of T on a quaternion that
// rounding moved off the unit sphere (a million steps of q * Exp(d)), and on any other quaternion.
template <typename T>
void renormalizedIsNormalized(T tol) {
  using QT = Quaternion<T>;
  using VT = azimuth::Vec3<T>;
  QT q = QT::identity(), drift = QT::identity();
  const VT d(T(0.003), T(-0.0021), T(0.0017));
  double worst_norm = 0, worst_diff = 0;
  for (int i = 0; i < 1000000; ++i) {
    drift = drift * QT::exp(d);  // never normalised: shows how far rounding drifts
    const QT p = q * QT::exp(d);
    const QT a = p.renormalized(), b = p.normalized();
    worst_diff = std::max(worst_diff, static_cast<double>((a.wxyz() - b.wxyz()).norm()));
    q = a;
    worst_norm = std::max(worst_norm, static_cast<double>(std::fabs(q.norm() - T(1))));
  }
  EXPECT_LT(worst_diff, tol);
  EXPECT_LT(worst_norm, tol);
  EXPECT_GT(std::fabs(drift.norm() - T(1)), 10 * worst_norm);  // the step is needed
  for (const QT& far : {QT(T(2), T(0), T(1), T(0)), QT(T(0.5), T(0.1), T(0), T(0)),
                        QT(T(1), T(0.01), T(0), T(0))}) {
    const QT a = far.renormalized(), b = far.normalized();
    EXPECT_LT((a.wxyz() - b.wxyz()).norm(), tol);
  }
}

TEST(Quaternion, RenormalizedIsNormalizedNearTheUnitSphere) {
  renormalizedIsNormalized<double>(1e-15);
  renormalizedIsNormalized<float>(3e-7f);
}

TEST(Quaternion, ShortestArc) {
  const V a = V(1, 2, -0.5).normalized(), b = V(-0.3, 0.1, 1).normalized();
  const Q q = azimuth::shortestArc(a, b);
  EXPECT_TRUE(q.rotate(a).isApprox(b, 1e-14));
  EXPECT_NEAR(q.angle(), std::acos(a.dot(b)), 1e-12);
  const Q flip = azimuth::shortestArc(a, V(-a));
  EXPECT_TRUE(flip.rotate(a).isApprox(-a, 1e-12));
}

TEST(Frames, EnuFromNedSwapsXYAndNegatesZ) {
  const Q m = azimuth::enuFromNed<double>();
  const V north_ned(1, 0, 0), east_ned(0, 1, 0), down_ned(0, 0, 1);
  EXPECT_TRUE(m.rotate(north_ned).isApprox(V(0, 1, 0), 1e-15));
  EXPECT_TRUE(m.rotate(east_ned).isApprox(V(1, 0, 0), 1e-15));
  EXPECT_TRUE(m.rotate(down_ned).isApprox(V(0, 0, -1), 1e-15));
  const Q q = Q(0.3, 0.1, -0.4, 0.8).normalized();
  const Q back =
      azimuth::frameToNed(azimuth::nedToFrame(q, azimuth::NavFrame::kEnu), azimuth::NavFrame::kEnu);
  EXPECT_TRUE(back.wxyz().isApprox(q.wxyz(), 1e-15));
}
