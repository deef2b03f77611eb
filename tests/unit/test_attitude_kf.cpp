// The default filter's Kalman filter (parts/attitude_kf.hpp) against dense references: the
// block-wise covariance prediction against F P F^T + Q, every written-out update against the dense
// Joseph form with the same confined gain, the transition against a numerical derivative of the
// strapdown step, and the interval prediction against the product of its sample steps.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "azimuth/core/parts/attitude_kf.hpp"

using namespace azimuth;
using Kf = parts::AttitudeKf<double>;
using M6 = Eigen::Matrix<double, 6, 6>;
using V6 = Eigen::Matrix<double, 6, 1>;

namespace {
M6 dense(const Kf& kf) {
  M6 P;
  P << kf.A, kf.B, kf.B.transpose(), kf.C;
  return P;
}
void setDense(Kf& kf, const M6& P) {
  kf.A = P.topLeftCorner<3, 3>();
  kf.B = P.topRightCorner<3, 3>();
  kf.C = P.bottomRightCorner<3, 3>();
}
M6 randomCovariance(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  M6 L;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) L(i, j) = n(rng) * (i < 3 ? 0.02 : 0.003);
  return L * L.transpose() + M6::Identity() * 1e-6;
}
// A filter with a random covariance (the states' magnitudes of the default filter).
Kf randomKf(std::mt19937& rng) {
  Kf kf;
  setDense(kf, randomCovariance(rng));
  return kf;
}
Quaternion<double> randomQ(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Quaternion<double>(n(rng), n(rng), n(rng), n(rng)).normalized();
}
// Joseph form with gain K: (I - K H) P (I - K H)^T + K R K^T.
template <int N>
M6 joseph(const M6& P, const Eigen::Matrix<double, N, 6>& H, const Eigen::Matrix<double, N, N>& R,
          const Eigen::Matrix<double, 6, N>& K) {
  const M6 IKH = M6::Identity() - K * H;
  return IKH * P * IKH.transpose() + K * R * K.transpose();
}
}  // namespace

TEST(AttitudeKf, IntervalPredictionIsFPFtPlusQ) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    Kf kf = randomKf(rng);
    const M6 P0 = dense(kf);
    Mat3<double> G = Mat3<double>::Zero();
    for (int k = 0; k < 3; ++k) G += 0.01 * randomQ(rng).toRotationMatrix();
    const double qa = 1e-7, phi = 0.999, qb = 1e-9;
    kf.predictCovariance(G, qa, phi, qb);
    M6 F = M6::Identity();
    F.topRightCorner<3, 3>() = -G;
    F.bottomRightCorner<3, 3>() *= phi;
    M6 Q = M6::Zero();
    Q.topLeftCorner<3, 3>().diagonal().setConstant(qa);
    Q.bottomRightCorner<3, 3>().diagonal().setConstant(qb);
    EXPECT_LT((dense(kf) - (F * P0 * F.transpose() + Q)).norm(), 1e-15);
  }
}

// The error model d' = d - R e dt (q_true = Exp(d) q): propagate a truth and an estimate that
// differ by (d, e) through one strapdown step, and compare the error after it with F (d, e).
TEST(AttitudeKf, TransitionMatchesTheNumericalDerivativeOfTheStrapdownStep) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Quaternion<double> q = randomQ(rng);
    const Vec3<double> w(n(rng), n(rng), n(rng)), b(0.01 * n(rng), 0.01 * n(rng), 0.01 * n(rng));
    const Vec3<double> d(1e-4 * n(rng), 1e-4 * n(rng), 1e-4 * n(rng));
    const Vec3<double> e(1e-4 * n(rng), 1e-4 * n(rng), 1e-4 * n(rng));
    const double dt = 0.01;
    Kf est;
    est.q_nb = q;
    const Mat3<double> R = est.integrate(w - b, dt);
    Kf truth;
    truth.q_nb = so3::lplus(q, d);
    truth.integrate(w - (b + e), dt);
    const Vec3<double> d1 = so3::lminus(truth.q_nb, est.q_nb);
    const Vec3<double> predicted = d - R * e * dt;
    // First order: the residual is second order in d, e and dt (~|w| dt |d|).
    EXPECT_LT((d1 - predicted).norm(), 0.02 * (d.norm() + e.norm() * dt) + 1e-12);
  }
}

TEST(AttitudeKf, TiltUpdateIsTwoScalarJosephUpdatesOfTheirConfinedGains) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    for (bool learn : {true, false}) {
      Kf kf;
      setDense(kf, randomCovariance(rng));
      const M6 P = dense(kf);
      Eigen::Matrix<double, 2, 3> J;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j) J(i, j) = 0.5 * n(rng);
      const double r = 1e-5, y0 = 0.01 * n(rng), y1 = 0.01 * n(rng);
      ASSERT_TRUE(kf.tiltUpdate(y0, y1, J, r, learn));
      // Reference: the two axes in turn, each the dense Joseph form of its confined gain, the
      // second's innovation relative to the first's correction.
      M6 Pr = P;
      V6 dx = V6::Zero();
      double nis = 0;
      for (int m = 0; m < 2; ++m) {
        Eigen::Matrix<double, 1, 6> H = Eigen::Matrix<double, 1, 6>::Zero();
        H(0, m) = 1;
        H.rightCols<3>() = J.row(m);
        const double S = (H * Pr * H.transpose())(0, 0) + r;
        V6 K = Pr * H.transpose() / S;
        K(2) = 0;  // never the heading
        if (!learn) K.tail<3>().setZero();
        const double y = (m == 0 ? y0 : y1) - (H * dx)(0, 0);
        nis += y * y / S;
        Pr = joseph<1>(Pr, H, Eigen::Matrix<double, 1, 1>(r), K);
        dx += K * y;
      }
      EXPECT_LT((dense(kf) - Pr).norm(), 1e-12 * P.norm()) << learn;
      EXPECT_LT((kf.dx_att - dx.head<3>()).norm(), 1e-12);
      EXPECT_LT((kf.dx_bias - dx.tail<3>()).norm(), 1e-12);
      EXPECT_NEAR(kf.tilt_nis, nis, 1e-9 * nis);
      EXPECT_EQ(kf.dx_att.z(), 0.0);
      if (!learn) {
        EXPECT_EQ(kf.dx_bias.norm(), 0.0);
      }
      if (learn) {
        // Unconfined but for the heading, which the tilt does not observe: the same as the
        // joint two-axis update's NIS y^T S^-1 y.
        Eigen::Matrix<double, 2, 6> H2 = Eigen::Matrix<double, 2, 6>::Zero();
        H2(0, 0) = H2(1, 1) = 1;
        H2.rightCols<3>() = J;
        const Eigen::Vector2d yv(y0, y1);
        const double joint =
            yv.dot((H2 * P * H2.transpose() + Eigen::Matrix2d::Identity() * r).inverse() * yv);
        EXPECT_NEAR(kf.tilt_nis, joint, 1e-9 * joint);
      }
    }
  }
}

TEST(AttitudeKf, HeadingUpdateIsTheJosephFormOfItsConfinedGain) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Kf kf = randomKf(rng);
    const M6 P = dense(kf);
    const double hx = n(rng), hy = n(rng), r = 1e-4, y = 0.02 * n(rng);
    Eigen::Matrix<double, 1, 6> H = Eigen::Matrix<double, 1, 6>::Zero();
    H << hx, hy, 1, 0, 0, 0;
    EXPECT_NEAR(kf.headingVariance(hx, hy), (H * P * H.transpose())(0, 0), 1e-15);
    ASSERT_TRUE(kf.headingUpdate(y, hx, hy, r));
    const double s = (H * P * H.transpose())(0, 0) + r;
    V6 k = P * H.transpose() / s;
    const double k2 = k(2);
    k.setZero();
    k(2) = k2;  // heading only
    EXPECT_LT((dense(kf) - joseph<1>(P, H, Eigen::Matrix<double, 1, 1>(r), k)).norm(),
              1e-12 * P.norm());
    EXPECT_NEAR(kf.dx_att.z(), k2 * y, 1e-15);
    EXPECT_EQ(kf.dx_att.x(), 0.0);
    EXPECT_EQ(kf.dx_bias.norm(), 0.0);
  }
}

TEST(AttitudeKf, BiasUpdateIsTheOptimalUpdate) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Kf kf = randomKf(rng);
    const M6 P = dense(kf);
    const Vec3<double> z(0.01 * n(rng), 0.01 * n(rng), 0.01 * n(rng));
    const double r = 1e-6;
    ASSERT_TRUE(kf.biasUpdate(z, r));
    Eigen::Matrix<double, 3, 6> H = Eigen::Matrix<double, 3, 6>::Zero();
    H.rightCols<3>().setIdentity();
    const Mat3<double> Rm = Mat3<double>::Identity() * r;
    const Eigen::Matrix<double, 6, 3> K =
        P * H.transpose() * (H * P * H.transpose() + Rm).inverse();
    EXPECT_LT((dense(kf) - joseph<3>(P, H, Rm, K)).norm(), 1e-12 * P.norm());
    const V6 dx = K * z;  // the bias estimate is 0
    EXPECT_LT((kf.dx_att - dx.head<3>()).norm(), 1e-12);
    EXPECT_LT((kf.dx_bias - dx.tail<3>()).norm(), 1e-12);
  }
}

// Updates of one interval are sequential: the second sees the correction of the first through
// y - H dx, as if it had been applied; the committed state then matches applying each in turn, up
// to the second-order difference between Exp(d1 + d2) and Exp(d2) Exp(d1).
TEST(AttitudeKf, GatheredCorrectionsMatchSequentialApplication) {
  std::mt19937 rng(6);
  Kf a;
  setDense(a, randomCovariance(rng));
  a.q_nb = randomQ(rng);
  Kf b = a;
  const Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Constant(0.1);
  // a: both updates gathered, then one commit.
  a.tiltUpdate(1e-4, -2e-4, J, 1e-5);
  a.headingUpdate(3e-4, 0.2, -0.1, 1e-4);
  a.commit(1.0);
  // b: the first committed before the second, whose innovation then changes by H dx.
  b.tiltUpdate(1e-4, -2e-4, J, 1e-5);
  const Vec3<double> d1 = b.dx_att;
  b.commit(1.0);
  b.headingUpdate(3e-4 - (d1.z() + 0.2 * d1.x() - 0.1 * d1.y()), 0.2, -0.1, 1e-4);
  b.commit(1.0);
  EXPECT_LT((a.q_nb.wxyz() - b.q_nb.wxyz()).norm(), 1e-7);
  EXPECT_LT((a.bias_b - b.bias_b).norm(), 1e-12);
}

TEST(AttitudeKf, VarianceCapKeepsACovariance) {
  std::mt19937 rng(8);
  Kf kf;
  setDense(kf, randomCovariance(rng));
  kf.addAttitudeVariance(100.0);
  kf.capAttitudeVariance(kPi<double> * kPi<double>);
  const M6 P = dense(kf);
  for (int i = 0; i < 3; ++i) EXPECT_LE(P(i, i), kPi<double> * kPi<double> * (1 + 1e-12));
  Eigen::SelfAdjointEigenSolver<M6> es(P);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
}
