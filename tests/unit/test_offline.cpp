// The offline smoother's backward step (run::rtsStep) against independent evidence: on a
// linear-Gaussian system with the default filter's structure (x = [attitude error; bias error],
// F = [[I, -G], [0, phi I]]) the forward Kalman filter plus the backward steps give the batch
// least-squares solution over all states, to rounding, and its covariance (the inverse of the
// normal matrix's diagonal blocks).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "azimuth/run/offline.hpp"

namespace {

using azimuth::run::Mat6;
using azimuth::run::Vec6;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Problem {
  std::vector<Mat6> F;  // F[k]: from k - 1 to k (F[0] unused)
  Mat6 Q, P0;
  Vec6 m0;
  Eigen::Matrix<double, 3, 6> H;
  Eigen::Matrix3d R;
  std::vector<Eigen::Vector3d> z;
};

Problem makeProblem(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  Problem p;
  p.F.resize(n);
  for (int k = 0; k < n; ++k) {
    Mat6 F = Mat6::Identity();
    Eigen::Matrix3d G;
    for (int i = 0; i < 9; ++i) G(i / 3, i % 3) = 0.01 * N(rng);
    F.topRightCorner<3, 3>() = -G;
    F.bottomRightCorner<3, 3>() *= 0.999;
    p.F[k] = F;
  }
  Vec6 q;
  q << 1e-4, 2e-4, 3e-4, 1e-6, 2e-6, 1e-6;
  p.Q = q.asDiagonal();
  Vec6 p0;
  p0 << 1e-2, 1e-2, 1.0, 1e-3, 1e-3, 1e-3;
  p.P0 = p0.asDiagonal();
  p.m0.setZero();
  // Tilt-and-heading-like measurements of the attitude, with a little of the bias mixed in.
  p.H.setZero();
  p.H.leftCols<3>().setIdentity();
  p.H(0, 4) = 0.3;
  p.H(2, 3) = -0.2;
  p.R = Eigen::Vector3d(1e-3, 2e-3, 5e-2).asDiagonal();
  // Truth and measurements.
  Vec6 x;
  for (int i = 0; i < 6; ++i) x[i] = std::sqrt(p.P0(i, i)) * N(rng);
  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      Vec6 w;
      for (int i = 0; i < 6; ++i) w[i] = std::sqrt(p.Q(i, i)) * N(rng);
      x = p.F[k] * x + w;
    }
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = std::sqrt(p.R(i, i)) * N(rng);
    p.z.push_back(p.H * x + v);
  }
  return p;
}

}  // namespace

TEST(OfflineSmoother, RtsStepsEqualBatchLeastSquaresOnALinearGaussianSystem) {
  const int n = 40;
  for (unsigned seed : {1u, 2u, 3u}) {
    const Problem p = makeProblem(n, seed);
    // Forward Kalman filter, keeping the posterior, its covariance and each correction.
    std::vector<Vec6> xf(n), dx(n);
    std::vector<Mat6> Pf(n);
    Vec6 x = p.m0;
    Mat6 P = p.P0;
    for (int k = 0; k < n; ++k) {
      if (k > 0) {
        x = p.F[k] * x;
        P = p.F[k] * P * p.F[k].transpose() + p.Q;
      }
      const Eigen::Matrix3d S = p.H * P * p.H.transpose() + p.R;
      const Eigen::Matrix<double, 6, 3> K = P * p.H.transpose() * S.inverse();
      dx[k] = K * (p.z[k] - p.H * x);
      x += dx[k];
      P = (Mat6::Identity() - K * p.H) * P;
      P = 0.5 * (P + P.transpose());
      xf[k] = x;
      Pf[k] = P;
    }
    // Backward steps.
    std::vector<Vec6> delta(n, Vec6::Zero());
    std::vector<Mat6> Ps(n);
    Ps[n - 1] = Pf[n - 1];
    for (int k = n - 2; k >= 0; --k)
      ASSERT_TRUE(azimuth::run::rtsStep(Pf[k], p.F[k + 1], p.Q, dx[k + 1], delta[k + 1], Ps[k + 1],
                                        delta[k], Ps[k]));
    // Batch least squares over all 6n states: the normal equations of the prior, the
    // measurements and the model.
    MatrixXd A = MatrixXd::Zero(6 * n, 6 * n);
    VectorXd b = VectorXd::Zero(6 * n);
    const Mat6 P0i = p.P0.inverse(), Qi = p.Q.inverse();
    const Eigen::Matrix3d Ri = p.R.inverse();
    A.block<6, 6>(0, 0) += P0i;
    b.segment<6>(0) += P0i * p.m0;
    for (int k = 0; k < n; ++k) {
      A.block<6, 6>(6 * k, 6 * k) += p.H.transpose() * Ri * p.H;
      b.segment<6>(6 * k) += p.H.transpose() * Ri * p.z[k];
      if (k == 0) continue;
      const Mat6& F = p.F[k];
      A.block<6, 6>(6 * k, 6 * k) += Qi;
      A.block<6, 6>(6 * (k - 1), 6 * (k - 1)) += F.transpose() * Qi * F;
      A.block<6, 6>(6 * k, 6 * (k - 1)) -= Qi * F;
      A.block<6, 6>(6 * (k - 1), 6 * k) -= F.transpose() * Qi;
    }
    const Eigen::LDLT<MatrixXd> ldlt(A);
    const VectorXd xs = ldlt.solve(b);
    const MatrixXd cov = ldlt.solve(MatrixXd::Identity(6 * n, 6 * n));
    for (int k = 0; k < n; ++k) {
      const Vec6 smoothed = xf[k] + delta[k];
      for (int i = 0; i < 6; ++i) {
        const double scale = std::sqrt(cov(6 * k + i, 6 * k + i));
        EXPECT_NEAR(smoothed[i], xs[6 * k + i], 1e-8 * scale) << "seed " << seed << " k " << k;
        EXPECT_NEAR(Ps[k](i, i), cov(6 * k + i, 6 * k + i), 1e-8 * cov(6 * k + i, 6 * k + i));
        // Never less certain than the forward estimate.
        EXPECT_LE(Ps[k](i, i), Pf[k](i, i) * (1 + 1e-12));
      }
    }
  }
}
